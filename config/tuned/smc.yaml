# ugv tune --controller smc --mission obstacles --held-out obstacle-free,real --plant /work/wt-tune/data/models/devastator_narx_thesis.json --bounds /work/wt-tune/config/tune.yaml --runs 128 --generations 60 --population 16 --sigma0 0.2 --seed 1
version: 1
controller: smc
controller_settings: {eps1: 0.3446130256208008, eps2: 0.9253562468073286, p1: 0.49986672304359764, p2: 0.6873896516379827, q1: 0.8306917837278759, q2: 0.03190169294701533}
apf: {d_m: 0.25454685356340523, eta: 0.08490158211965662, h: 5.067362552898298, k_att: 3.1087911254515537, rho0_m: 1.8437544366487715, theta_rad: 0.7168066683685343, v_max_m_s: 0.401057219510907}
