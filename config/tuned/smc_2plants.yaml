# ugv tune --controller smc --mission obstacles --held-out obstacle-free,real --plant data/models/devastator_narx_thesis.json,twin --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.5176029403279643 at the start, 0.8936234582597498 tuned (60 generations, 976 candidates)
# J on the held-out missions: 0.5846 at the start, 0.5933 tuned (200 runs each); success 100.0 % -> 100.0 %
version: 1
controller: smc
controller_settings: {eps1: 0.44966013529207827, eps2: 0.4692619524416945, p1: 0.526330485557551, p2: 0.3319266638122405, q1: 0.6481867405840327, q2: 0.03891254205544794}
apf: {d_m: 0.6387762558042593, eta: 0.4478744234657823, h: 1.5073516868599637, k_att: 2.9964589831050645, rho0_m: 1.1105160904367875, theta_rad: 0.7311866742904938, v_max_m_s: 0.5643050181589176}
