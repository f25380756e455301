"""Physical constants used throughout eclimb (docs/method.md: Conventions, Equations of motion).

All values are SI.
"""

#: Standard gravity g_s [m s-2]; the reference of energy height and of every Isp.
G_STANDARD = 9.80665

#: Mean Earth radius R [m].
EARTH_RADIUS = 6_371_000.0

#: Earth rotation rate ω_E [rad s-1].
EARTH_ROTATION_RATE = 7.292115e-5

#: Molar gas constant used by the U.S. Standard Atmosphere 1976 [J mol-1 K-1].
US76_GAS_CONSTANT = 8.31432

#: Ratio of specific heats of air used for the speed of sound [1].
AIR_HEAT_CAPACITY_RATIO = 1.4
