# Guidance references from the artificial potential field (thesis §3.2.1, docs/simulation.md).
Header header
float64 Vref    # V_d, speed reference [m/s]
float64 Psiref  # psi_d, heading reference [rad], wrapped to (-pi, pi]
