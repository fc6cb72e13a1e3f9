"""The input files: the schema and shared keys, the readers and loaders of the three kinds (te/le ``section``,
``[[surface]]`` ``surfaces``, ``wing``), their scenarios and the template writer."""
