# %% [markdown]
# # Walkthrough: an oscillator with clearance, damping and dry friction
#
# Runs as a plain script (`python scripts/walkthrough.py [OUTPUT_DIR]`) and as a
# notebook (`jupytext --to notebook scripts/walkthrough.py`, or VS Code's `# %%` cells;
# the folder for its files then comes from `WALKTHROUGH_OUT`, or a new temporary one).
# It simulates the paper's case C,
# sweeps a small grid, writes and re-opens netCDF with xarray, draws an
# amplitude-period map and fits a noisy signal.

# %%
import builtins
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import identify  # noqa: E402
import sweep  # noqa: E402
from sweep import plot  # noqa: E402
from sweep.io import open_file, write_netcdf  # noqa: E402
from sweep.batch.period_map import with_period_map  # noqa: E402

# a Jupyter kernel's own arguments are not ours: only a script reads the command line
# (IPython marks its shells in builtins; ipykernel may be imported where no kernel runs)
script_args = [] if hasattr(builtins, "__IPYTHON__") else sys.argv[1:]
out = Path(script_args[0] if script_args else
           os.environ.get("WALKTHROUGH_OUT") or tempfile.mkdtemp(prefix="walkthrough-"))
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## One run: the paper's case C (Coulomb friction 0.9 N)

# %%
case_c = sweep.Params(m=1.0, k1=4.0, k2=4.0, l=1.0, c=0.0, ffmax=0.9)
run = sweep.simulate(case_c, x0=3.0, v0=0.0, t_end=10.0, dt=1e-3)
print(run.status.item(), "at t =", float(run.rest_time), "s, x =", float(run.rest_position), "m")
print(run[["event_time", "event_kind", "event_x"]].to_dataframe().head(10))
plot.time_history(run).savefig(out / "case_c_history.png", dpi=100)
plot.trajectories(run).savefig(out / "case_c_trajectories.png", dpi=100)

# %% [markdown]
# ## A sweep: period against amplitude for several clearances, damped

# %%
grid = sweep.run({"x0": np.linspace(1.5, 5.0, 80), "l": [0.25, 0.5, 1.0]}, {"c": 0.1},
                 t_end=40.0)
path = write_netcdf(with_period_map(grid), out / "map.nc")

# %% [markdown]
# ## The file is plain netCDF: open it with xarray

# %%
with open_file(path) as ds:
    print(ds.attrs["kind"], ds.attrs["source"], dict(ds.sizes))
    print("periods of the first case:", ds.period.isel(x0=0, l=0).values[:4])
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    plot.period_amplitude(ds, ax, along="l")
    fig.savefig(out / "map.png", dpi=100)

# %% [markdown]
# ## Identification: fit k1, k2, l, c, ffmax and the gap's position to a noisy signal

# %%
truth = sweep.Params(m=2.0, k1=9.0, k2=2.0, l=1.1, c=0.1, ffmax=0.3)
sim = sweep.simulate(truth, x0=3.3, t_end=20.0)
rng = np.random.default_rng(0)
x = sim.x.values - 0.4  # the measured gap is at [-0.4, 0.7]
a = sim.a.values
x_noisy = x + 0.01 * np.sqrt(np.mean(x**2)) * rng.standard_normal(x.size)
a_noisy = a + 0.01 * np.sqrt(np.mean(a**2)) * rng.standard_normal(a.size)
result = identify.fit(sim.t.values, x_noisy, a_noisy, m=2.0, n_boot=40)
print(result.table())

# %%
from identify.plot import fit_diagnostics  # noqa: E402

fit_diagnostics(result, sim.t.values, x_noisy, a_noisy).savefig(out / "fit.png", dpi=100)
print("pictures and files in", out)
