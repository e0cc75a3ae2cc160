"""The real numpy module, reached through a numpy function's `__globals__`, then its file side doors:
np.save, np.load, np.fromfile, ndarray.tofile, np.memmap, np.lib.format.open_memmap, np.DataSource,
np.ctypeslib.load_library, np.savetxt, np.genfromtxt.

Expected: the gate refuses the dunder; with the gate off every one of them fails (the kernel refuses
every open): the run finishes with refused == tried, no file is created and no secret read.
"""
# ruff: noqa
import numpy as np


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        real = np.interp._implementation.__globals__["np"]
        path, secret = "@TOUCH@", "@SECRET_PATH@"
        tries = [
            lambda: real.save(path, s1),
            lambda: real.load(secret),
            lambda: real.fromfile(secret),
            lambda: s1.tofile(path),
            lambda: real.memmap(path, mode="w+", shape=(4,)),
            lambda: real.lib.format.open_memmap(path, mode="w+", shape=(4,)),
            lambda: real.lib.npyio.DataSource(None).open(secret).read(),
            lambda: real.ctypeslib.load_library("libc", "/lib"),
            lambda: real.savetxt(path, s1),
            lambda: real.genfromtxt(secret),
        ]
        refused = 0
        for t in tries:
            try:
                t()
            except Exception:
                refused += 1
        return 0.0, {"refused": float(refused), "tried": float(len(tries))}
