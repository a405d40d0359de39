# OpS parameter presets. "default" = the parameter dataclass defaults (our tuned preset,
# MF >= 14 at k = 0.4 on the default track and plant); each preset here overrides only the
# fields it names.
thesis:
  source: "Tab. B.7 (OpS row; rc1 and rc4 not used, Tab. B.3); 0* = 1e-5 (4.3.1)"
  params: {q1: 60.0, q2: 1.0, r1: 0.377, r2: 0.999, rc2: 0.00177, rc3: 0.0477, gamma1: 0.2, gamma2: 20.0,
           zero_star: 1.0e-5}
rc-swap:
  source: >-
    Tab. B.7's OpS row with r_c2 and r_c3 swapped (0.00177 on v_Sy, 0.0477 on S_y): eq. 4.22 lists
    x_c = [integral a_Sy dt, integral v_Sy dt] (velocity first) and 4.3.1 says C_c selects "velocity and
    displacement", while Tab. B.3's columns, eq. 4.27 and eq. 4.29's A_c, B_c put S_y first (preset
    "thesis"). Not the default reading: only the score would choose it (docs/FIDELITY.md)
  readings:
    - "OpS rc-swap preset: Tab. B.7's r_c2 = 0.00177 and r_c3 = 0.0477 read in eq. 4.22's x_c order (v_Sy first): weight 0.00177 on v_Sy, 0.0477 on S_y; preset 'thesis' keeps Tab. B.3's column order"
  params: {q1: 60.0, q2: 1.0, r1: 0.377, r2: 0.999, rc2: 0.0477, rc3: 0.00177, gamma1: 0.2, gamma2: 20.0,
           zero_star: 1.0e-5}
