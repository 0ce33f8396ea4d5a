"""CSV records as a lab's camera writes them, from a crane the tests define: three damped
modes, noise, dropouts; and malformed files, each with the reason it must be refused."""

import numpy as np
from linear_crane import camera

# the test's own crane: three damped modes, with a shape on two hooks each
MODES = [(0.52, 0.02, (3.0, -1.5)), (0.91, 0.01, (1.0, 2.0)), (1.63, 0.005, (0.6, 0.4))]
RATE = 25.0


def lab_record(seed: int, shaper=None, columns=("phi_1", "phi_2")) -> str:
    """A CSV as a lab's camera writes it: noise, dropouts, an extra column, 4 decimals."""
    t = np.arange(0.0, 50.0, 1 / RATE)
    Y = np.zeros((t.size, 2))
    for f, z, shape in MODES:
        w = 2 * np.pi * f
        if shaper is None:
            r = np.exp(-z * w * t) * np.cos(w * np.sqrt(1 - z * z) * t + 0.3)
        else:  # superposed impulse responses, from the shaper's last impulse on
            tt = t[:, None] + shaper.times[-1] - shaper.times[None, :]
            r = (shaper.amplitudes * np.exp(-z * w * tt) * np.cos(w * np.sqrt(1 - z * z) * tt
                                                                  + 0.3)).sum(axis=1)  # fmt: skip
        Y += r[:, None] * np.asarray(shape)[None, :]
    Y = camera(Y, 0.3, seed, dropouts=10)
    lines = [f"t,{columns[0]},{columns[1]},marker_quality"]
    lines += [f"{ti:.4f},{a:.5f},{b:.5f},0.9" for ti, (a, b) in zip(t, Y)]
    return "\n".join(lines) + "\n"


GOOD = lab_record(seed=4)
BAD = {
    "no header": ("\n".join(GOOD.splitlines()[1:]), "no header row"),
    "uneven steps": (GOOD.replace("\n1.0000,", "\n1.0150,", 1), "uneven time steps"),
    "missing column": (GOOD.replace("phi_2", "phi_two", 1), "no column 'phi_2'"),
    "not numbers": (GOOD.replace("\n2.0000,", "\n2.0000,abc", 1), "'abc"),
    "time goes back": (GOOD.replace("\n2.0000,", "\n1.8000,", 1), "does not increase"),
    "too short": ("\n".join(GOOD.splitlines()[:20]), "at least 100"),
    "empty": ("", "empty file"),
    "not degrees": (GOOD.replace("\n2.0000,", "\n2.0000,4000", 1), "not an angle in degrees"),
    "a dead channel": (
        "t,phi_1,phi_2\n" + "".join(f"{k / 25:.4f},{np.sin(k / 4):.4f},0\n" for k in range(300)),
        "column phi_2 has no data",
    ),
}
