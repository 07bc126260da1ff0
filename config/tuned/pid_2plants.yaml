# ugv tune --controller pid --mission obstacles --held-out obstacle-free,real --plant data/models/devastator_narx_thesis.json,twin --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.1383756228378907 at the start, 1.0157033237743458 tuned (60 generations, 976 candidates)
# J on the held-out missions: 0.9246 at the start, 0.5939 tuned (200 runs each); success 97.2 % -> 99.9 %
version: 1
controller: pid
controller_settings: {heading_kd: 0, heading_ki: 0.26952504688341067, heading_kp: 1.1012018574791902, k_ff: 1.4040949170579933, speed_kd: 0.25991932167985327, speed_ki: 4.593782106221727, speed_kp: 0.29994088242616457}
apf: {d_m: 0.21381373237133075, eta: 0.06521155683104375, h: 5.063438856050681, k_att: 1.6649675732610814, rho0_m: 0.9811340955438346, theta_rad: 1.488989433178959, v_max_m_s: 0.38716059711676054}
