# ugv tune --controller pid --mission obstacles --held-out obstacle-free,real --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.0234290312921037 at the start, 0.8356831898388344 tuned (60 generations, 976 candidates)
# J on the held-out missions (200 runs each): 0.9215276116403988 at the start, 0.5777940944345836 tuned; success 97.2 % -> 100.0 %
version: 1
controller: pid
controller_settings: {heading_kd: 0.002529371427845194, heading_ki: 0.15969887509623107, heading_kp: 0.47009888654802423, k_ff: 0.7084777207631789, speed_kd: 0.04703937262966161, speed_ki: 0.09828882110341657, speed_kp: 0.9634122984115202}
apf: {d_m: 0.700104050913898, eta: 0.1721352503735155, h: 4.47732377259655, k_att: 2.349645277026197, rho0_m: 1.4717866680564315, theta_rad: 0.5922238898116561, v_max_m_s: 0.5675056389728244}
