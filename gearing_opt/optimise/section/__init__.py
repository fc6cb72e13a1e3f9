"""The te/le section's schedule optimisers: the shorthand over the linear system, the convex and robust LPs, the
nonlinear NLPs, the fixed-gearing baselines, friction."""
