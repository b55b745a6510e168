"""Physical constants used throughout wectune (SI units)."""
RHO_SEAWATER_KG_M3 = 1025.0
GRAVITY_M_S2 = 9.81

#: Default saturation of the PTO force (passive control) or of each PTO term (reactive), N.
DEFAULT_FMAX_N = 5e5

#: Default upper bound of the simulation step, s.
DEFAULT_DT_S = 0.1
