"""Analysis of learned transforms: feature selection, affordance association, feature projection, report."""
