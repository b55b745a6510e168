"""Physical constants used throughout wectune (SI units)."""
RHO_SEAWATER_KG_M3 = 1025.0
GRAVITY_M_S2 = 9.81
