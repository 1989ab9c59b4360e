"""affordlearn: learn which actions objects afford, and why, from RGB-D captures.

Reproduces and extends Hjelm, Ek, Detry and Kragic, "Invariant Feature Mappings for
Generalizing Affordance Understanding Using Regularized Metric Learning".
"""

__version__ = "0.1.0"
