# Criteria profiles (thresholds of the well-tuned index, the penalty functions and the
# objective measures).  SI units: m/s^2, rad/s, rad/s^2, m.
#
# `default` is complete (Tab. 5.9 plus the documented mcatune defaults where the thesis is
# silent); every other profile `inherits` a profile and overrides a few fields.
# Field meanings: see criteria/profile.py (CriteriaProfile).
profiles:
  default:
    description: "Tab. 5.9 criteria of the well-tuned index (thesis 5.3.3)"
    delta_O: 0.17               # m/s^2, otolith threshold (Tab. 5.9)
    omega_th: 0.10471975511965977  # rad/s, 6 deg/s (Tab. 5.9, Nesti et al. 2012)
    omega_dot_th: 0.2           # rad/s^2; Tab. 5.9 prints "11 (deg/s)", the text (5.3.3) uses 0.2 rad/s^2
    k_S_min: 0.36               # Tab. 5.9
    k_S_max: 1.0                # Tab. 5.9
    k_S1_min: 0.9               # 5.3.3 around eq. 5.15: 0.9 <= k_S1 <= 1, so [0.36, 1] = [0.4, 1] x [0.9, 1]
    k_S1_max: 1.0
    scale_criterion: k_S        # C4*/J_sc judge k_S (Tab. 5.9); a study at a fixed outer k judges k_S1
    k_a_min: 0.5                # Tab. 5.9 ("k_a")
    k_fT: 0.1                   # m/s^2 (Tab. 5.9)
    k_e: 1.0                    # Tab. 5.9
    h: 0.5                      # m, head eccentricity bound (5.3.3: h in [0, 0.5] m)
    k_O: 1.0                    # shaping of J_fsh (Tab. 5.12 remark 4; 1 in Tab. 5.13, C.1, C.2)
    delta_S: 0.10471975511965977  # rad/s, threshold of J_omega and eq. 5.13; mcatune: = omega_th
    k_Jsc: 0.1                  # in-range amplitude of J_sc (Tab. 5.12 remark 5; value not given)
    J_sc_continuous: true       # mcatune: J_sc continuous at k_S_min (SPEC §5 reconstruction jumps there)
    pitch_in_C2: true           # C2* and J_omega/J_omega_dot also cover pitch (5.4.3, Fig. 5.15c)
    surge_in_C3: true           # C3* and J_fsh also cover the surge shape error (Tab. 6.1 C3,2)
    a_max: 14.0                 # m/s^2, Pouliot normaliser (eq. 5.2); mcatune: |a_y| bound of Tab. B.10
    omega_max: 1.0              # rad/s, Pouliot normaliser (eq. 5.2); mcatune choice, thesis silent
    derivative_scheme: central2  # numpy.gradient, 2nd-order central, 2nd-order one-sided edges
    pi_error_measure: rms       # Pouliot "average square error": rms (root-mean-square) or mse

  # ZyRo auto-tuning limit values, Tab. 5.13 (AT1: k_S free in [0.4, 1]).
  zyro-AT1:
    inherits: default
    description: "ZyRo auto-tuning AT1 limits (Tab. 5.13)"
    k_O: 1.0
    delta_O: 0.17
    delta_S: 0.1
    omega_dot_th: 0.2
    k_S_min: 0.4
    k_S_max: 1.0
    k_a_min: 0.4

  zyro-AT2:
    inherits: default
    description: "ZyRo auto-tuning AT2 limits (Tab. 5.13, k_S fixed at 0.4)"
    k_O: 1.0
    delta_O: 0.17
    delta_S: 0.1
    omega_dot_th: 0.2
    k_S_min: 0.4
    k_S_max: 0.4
    k_a_min: 0.4

  zyro-AT3:
    inherits: default
    description: "ZyRo auto-tuning AT3 limits (Tab. 5.13, k_S fixed at 0.4, k_a,min 0.5)"
    k_O: 1.0
    delta_O: 0.17
    delta_S: 0.1
    omega_dot_th: 0.2
    k_S_min: 0.4
    k_S_max: 0.4
    k_a_min: 0.5

  # CLRN auto-tuning limit values, Tab. C.1 (shared by AT1 and AT2).
  clrn-AT:
    inherits: default
    description: "CLRN auto-tuning limits (Tab. C.1)"
    k_O: 1.0
    delta_O: 0.17
    delta_S: 0.1
    omega_dot_th: 0.2
    k_S_min: 0.4
    k_S_max: 1.0
    k_a_min: 0.6

  # CLG auto-tuning limit values, Tab. C.2 (shared by AT1 and AT2).
  clg-AT:
    inherits: default
    description: "CLG auto-tuning limits (Tab. C.2)"
    k_O: 1.0
    delta_O: 0.17
    delta_S: 0.1
    omega_dot_th: 0.2
    k_S_min: 0.4
    k_S_max: 1.0
    k_a_min: 0.6

  # C3* read as in Ch. 5, which judges the lateral shape error only (the surge component of C3*
  # is Tab. 6.1's C3,2); compared with the thesis's e_sh column by benchmarks/fidelity_cv.py.
  lateral-C3:
    inherits: default
    description: "Tab. 5.9 criteria with C3* (and J_fsh) on the lateral shape error only"
    surge_in_C3: false
