# ADRN parameter presets. "default" = the parameter dataclass defaults (our tuned preset,
# MF >= 14 at k = 0.4 on the default track and plant); each preset here overrides only the
# fields it names.
thesis:
  source: >-
    Tab. B.5 (p20 in Reid & Nahon's sign, applied with sigma = -1), with the sway feedback constants
    read as k_y1 = 0.04, k_y2 = 0.0001 (printed k_y1 = 0.0001, k_y2 = 0.04, preset "printed"): 5.4.2
    chooses k_1, k_2 "according to the damping factor and natural break-frequency of a second
    high-pass washout filter", i.e. k_y1 = 2 zeta omega_n, k_y2 = omega_n^2; as printed that is
    zeta = 0.00025 at omega_n = 0.2 rad/s (an undamped 31 s sway oscillation), read the other way
    zeta = 2 at omega_n = 0.01 rad/s. zeta = 2 is outside the classical filters' range of Tab. B.4
    (zeta 1 ... 1.4), so the text does not confirm the reading; the rows it reproduces (k = 0.4 ... 0.6)
    show only that the sway washout is negligible on a 44 s ride (poles at -0.0027 and -0.037 1/s).
    Not in the table, kept at the mcatune defaults: LIM tilt-rate limit = omega_th = 6 deg/s, tilt angle
    limit 30 deg, bounds p1 in [0, 1.5], p2 in [-1, 0], p3 in [0, 1.5]
  readings:
    - "ADRN thesis preset: Tab. B.5's k_y1 = 0.0001, k_y2 = 0.04 read as k_y1 = 0.04, k_y2 = 0.0001 (2 zeta omega_n and omega_n^2 of a second-order washout: zeta = 2, omega_n = 0.01 rad/s; as printed zeta = 0.00025); zeta = 2 is outside Tab. B.4's range (1 ... 1.4): the rows only show that the sway washout is negligible; preset 'printed' keeps the printed order"
  params: {G1: 0.47, G2: 0.00579, G3: 0.0108, p10: 1.0, p20: -0.121, p30: 0.7, rho: 1.0,
           k_y1: 0.04, k_y2: 0.0001, w1: 0.06, w2: 0.002, w3: 0.0001, w4: 0.0, w5: 0.0,
           w6: 0.194, w7: 17.26, w8: 46.45}
printed:
  source: >-
    Tab. B.5 exactly as printed (k_y1 = 0.0001, k_y2 = 0.04); p20 in Reid & Nahon's sign, applied
    with sigma = -1; LIM limits and p bounds as in "thesis"
  params: {G1: 0.47, G2: 0.00579, G3: 0.0108, p10: 1.0, p20: -0.121, p30: 0.7, rho: 1.0,
           k_y1: 0.0001, k_y2: 0.04, w1: 0.06, w2: 0.002, w3: 0.0001, w4: 0.0, w5: 0.0,
           w6: 0.194, w7: 17.26, w8: 46.45}
