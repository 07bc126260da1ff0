# ugv tune --controller smc-robust --mission obstacles --held-out obstacle-free,real --plant data/models/devastator_narx_thesis.json,twin --runs 128 --held-out-runs 200 --generations 60 --population 16 --sigma0 0.2 --seed 1 --planner none
# J on the tuned-on missions: 1.0238572349785544 at the start, 0.8102845741095588 tuned (60 generations, 976 candidates)
# J on the held-out missions: 0.5676 at the start, 0.5800 tuned (200 runs each); success 100.0 % -> 100.0 %
version: 1
controller: smc-robust
controller_settings: {eps1: 0.04442945741813923, eps2: 0.6535907109614891, k_y: 5.561268727723308, lead_max_m: 0.10740047833962468, omega_max_rad_s: 1.8463247979960706, p1: 0.028797774351034162, p2: 0.503434437241894, q1: 0.4291679296967858, q2: 3.722921048979241, track_ki: 0.7501603975927227, track_kp: 0.35992597087899, turn_gain: 2.6150244396722067, turn_rate_max_rad_s: 1.2387355445953734, v_max_m_s: 0.2718480902985021, v_ref_scale: 0.9201618371394509}
apf: {d_m: 0.38996145251212333, eta: 0.01622600321510157, h: 1.8732333086122177, k_att: 0.4049531882040911, rho0_m: 1.294977836030834, theta_rad: 0.2, v_max_m_s: 0.31658227794922433}
