"""The DC motor case study of SysIdentPy with ugv (docs/python.md): FROLS polynomial NARX,
ylag = xlag = 2, degree 2, BIC; free run on the validation half, RRSE, plot."""
import matplotlib; matplotlib.use("Agg")  # noqa: E702  (files, no display)
import matplotlib.pyplot as plt, numpy as np, os, pandas as pd, ugv  # noqa: E401

df = pd.read_csv("data/benchmarks/dc_motor_generator/generator_d500.csv")
x_train, y_train = df[["uEst"]].to_numpy(float), df[["yEst"]].to_numpy(float)
x_valid, y_valid = df[["uVal"]].to_numpy(float), df[["yVal"]].to_numpy(float)
data = ugv.data_from_arrays(x_train, y_train, 1.0, val_u=x_valid, val_y=y_valid)
fit = ugv.identify(data, "narx", nonlinearity="polynomial", degree=2, na=2, nb=2, criterion="bic")
yhat = fit.model.simulate(x_valid, y_valid)  # free run from the first two measured samples
rrse = np.linalg.norm(y_valid - yhat) / np.linalg.norm(y_valid - y_valid.mean())
print(f"{fit.model.description}: RRSE {rrse:.4f} (SysIdentPy's case study: 0.0568)")
plt.plot(y_valid, label="measured"); plt.plot(yhat, "--", label="free run"); plt.legend()  # noqa: E702
os.makedirs("out/python", exist_ok=True); plt.savefig("out/python/dc_motor.png")  # noqa: E702
