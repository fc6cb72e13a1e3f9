"""The shell: the command line (``cli``), the batch runner, the Python API and the output writer."""
