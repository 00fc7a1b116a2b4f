"""CasADi fits of discrete controllers to the inverse (Eqs. 36-37) -> DiscreteFeedforward."""

from ffgen.fit.fitting import fit

__all__ = ["fit"]
