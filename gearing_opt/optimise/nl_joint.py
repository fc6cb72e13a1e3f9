"""placeholder"""
def solve_joint(setup, nlp, lam, outcomes):
    raise NotImplementedError
