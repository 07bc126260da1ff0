# ugv tune --controller smc --mission obstacles --held-out obstacle-free,real --bounds config/tuned/bounds_actuation.yaml --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.5178711652559347 at the start, 0.7928507280917398 tuned (60 generations, 976 candidates)
# J on the held-out missions (200 runs each): 0.5825188907434771 at the start, 0.484401739376805 tuned; success 100.0 % -> 100.0 %
version: 1
controller: smc
controller_settings: {eps1: 0.5336494999881971, eps2: 0.838783909209042, omega_max: 0.23745967035217902, p1: 0.8752103952782404, p2: 0.2795724416234879, q1: 3.5408297789283227, q2: 0.09267871668929085, v_max: 0.6}
apf: {d_m: 0.2, eta: 0.0794477066041721, h: 3.575990929004608, k_att: 2.3603277091313184, rho0_m: 2, theta_rad: 1.2810813077126415, v_max_m_s: 0.5105710861190217}
