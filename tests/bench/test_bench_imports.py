"""Issue 34: what a command costs before it starts, this tree beside the tree before the
issue's lazy imports (a git worktree of BEFORE), run in turn, a fresh process each, from
a neutral directory so each imports its own tree."""

import statistics

from conftest import ROOT, readme_row, table, tree_wall

COMMANDS = {
    "--help": ["--help"],
    "move": ["move", "--bridge", "1.2", "--json"],
    "shaper si": ["shaper", "si", "--freq", "0.3842", "--freq", "0.7959", "--json"],
    "identify": ["identify", "--json"],
}
RUNS = 7


def test_bench_command_start(before_tree, tmp_path):
    rows, now, then, faster = [], {}, {}, {}
    for name, argv in COMMANDS.items():
        tree_wall(ROOT, argv, tmp_path), tree_wall(before_tree, argv, tmp_path)  # warm both caches
        a, b = [], []
        for _ in range(RUNS):  # in turn: a drifting machine moves both alike
            a.append(tree_wall(ROOT, argv, tmp_path))
            b.append(tree_wall(before_tree, argv, tmp_path))
        now[name], then[name] = statistics.median(a), statistics.median(b)
        ratio = statistics.median(x / y for x, y in zip(a, b))
        faster[name] = 100 * (1 - ratio)
        rows.append([f"dualhoist {' '.join(argv)}", f"{now[name]:.2f}", f"{then[name]:.2f}",
                     f"{ratio:.2f}", f"{100 * (1 - ratio):.0f} %"])  # fmt: skip
    table(f"command wall time, median of {RUNS}: this tree / before issue 34",
          ["command", "now s", "before s", "now/before", "faster by"], rows)  # fmt: skip
    names = list(COMMANDS)
    # issue 34's goals: --help under 0.35 s; move, si and identify 30 % faster or more
    verdicts = [f"--help {now['--help']:.2f} s ({'met' if now['--help'] < 0.35 else 'MISSED'})"]
    verdicts += [f"{k} {faster[k]:.0f} % ({'met' if faster[k] >= 30 else 'MISSED'})"
                 for k in names[1:]]  # fmt: skip
    readme_row(
        "command wall time now / before issue 34's lazy imports: --help / move / shaper si"
        " / identify",
        " / ".join(f"{now[k]:.2f}" for k in names)
        + " s, before "
        + " / ".join(f"{then[k]:.2f}" for k in names)
        + " s; goals (--help < 0.35 s, the others 30 % faster): "
        + ", ".join(verdicts),
    )
