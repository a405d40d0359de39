# OpTYM parameter presets. "default" = the parameter dataclass defaults (our tuned preset,
# MF >= 14 at k = 0.4 on the default track and plant); each preset here overrides only the
# fields it names.
thesis:
  source: "Tab. B.7 (OpTYM row); 0* = 1e-5; r_Sz = 0.55 m, the packaged plant's a_E (EE to head, 4.3.3; plant geometry, never a preset value); tilt-rate limit = omega_th
    (Fig. 4.8, value not given); nonlinear scale of A.3 = identity (its factors are not given)"
  params: {q1: 5.0, q2: 42.0, r1: 1.0, r2: 20.0, rc1: 0.0008, rc2: 0.001, rc3: 0.0001, rc4: 5.0, gamma1: 0.1,
           gamma2: 0.2, zero_star: 1.0e-5, tilt_rate_limit: 0.10471975511965977, scale_s0: 1.0,
           scale_s1: 1.0, scale_a_max: 3.0, scale_b_max: 3.0}
