# ugv tune bounds for config/tuned/*_actuation.yaml: the parameter tables' tuning --planner none
# bounds (`ugv tune --help` lists them) plus the controllers' actuation limits (the
# thesis caps |omega_c| <= 0.10 and v_c <= 0.45; docs/tuning.md, "Results"), searched
# after each controller's table parameters, and a wider clearance margin.
#
# A bounds file only says what differs from the tables: NAME: {lo: LO, hi: HI} with
# optional log: true replaces a parameter's bounds (or adds one the table does not
# search), NAME: fixed keeps it at its start value; bounds must lie in the table's
# range. Cost weights not given keep their defaults (src/ugv/sim/tuning.h).
version: 1

cost:
  safe_clearance_m: 0.45

controllers:
  smc:
    omega_max: {lo: 0.05, hi: 0.35}
    v_max: {lo: 0.25, hi: 0.6}
  pid:
    omega_max: {lo: 0.05, hi: 0.35}
    v_max: {lo: 0.25, hi: 0.6}
