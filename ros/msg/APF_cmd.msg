# Guidance references from the artificial potential field (thesis §3.2.1, SPEC §5).
Header header
float64 Vref    # V_d, speed reference [m/s]
float64 Psiref  # psi_d, heading reference [rad], wrapped to (-pi, pi]
