# ugv tune --controller smc --mission obstacles --held-out obstacle-free,real --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.3932853032196395 at the start, 0.8517366271084426 tuned (60 generations, 976 candidates)
# J on the held-out missions (200 runs each): 0.5825188907434771 at the start, 0.5991300213150423 tuned; success 100.0 % -> 100.0 %
version: 1
controller: smc
controller_settings: {eps1: 0.2345879041969886, eps2: 0.9671625710149948, p1: 0.5016269977298858, p2: 0.6596467788654096, q1: 1.0010787563288468, q2: 0.030537868067753025}
apf: {d_m: 0.35452870992101493, eta: 0.13981372298950118, h: 4.847821703534747, k_att: 3.661957594131054, rho0_m: 1.9019455963831928, theta_rad: 0.7035543871576544, v_max_m_s: 0.37983989948940167}
