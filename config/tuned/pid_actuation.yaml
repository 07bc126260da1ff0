# ugv tune --controller pid --mission obstacles --held-out obstacle-free,real --bounds config/tuned/bounds_actuation.yaml --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.1354591611891172 at the start, 0.753032509245638 tuned (60 generations, 976 candidates)
# J on the held-out missions (200 runs each): 0.9215276116403988 at the start, 0.4727278094843038 tuned; success 97.2 % -> 100.0 %
version: 1
controller: pid
controller_settings: {heading_kd: 0.07022688685817496, heading_ki: 0.46477671473117566, heading_kp: 0.4778606422794598, k_ff: 1.148344762526397, omega_max: 0.19684335507029066, speed_kd: 0.3121609031697465, speed_ki: 3.1979617585186624, speed_kp: 0.1251107776774486, v_max: 0.6}
apf: {d_m: 0.3676350500582847, eta: 0.06231510545113878, h: 2.4074753654962318, k_att: 0.7416835588586906, rho0_m: 1.1983277602062277, theta_rad: 0.8885935821144095, v_max_m_s: 0.4653819190083739}
