"""Reproduce Table 2 of Eritenel & Parker (2009): the lowest ten modes for 4 and 5 planets."""

import planetmodes as pm

PAPER = {
    4: [(953, "R-A"), (3120, "T-T"), (3120, "T-T"), (3251, "R-A"), (3743, "R-A"),
        (5426, "T-T"), (5426, "T-T"), (8177, "P"), (8537, "T-T"), (8537, "T-T")],
    5: [(1011, "R-A"), (3068, "T-T"), (3068, "T-T"), (3114, "R-A"), (3670, "R-A"),
        (5184, "T-T"), (5184, "T-T"), (8177, "P"), (8177, "P"), (8506, "R-A")],
}

for planets in (4, 5):
    modes = pm.examples.eritenel_parker_2009(planets=planets).modes()
    print(f"Eritenel-Parker 2009, Table 1 gear, {planets} planets ({modes.method} solver)")
    print(modes.table(count=10))
    worst = max(abs(f - hz) / hz for f, (hz, _) in zip(modes.frequencies_hz, PAPER[planets]))
    print(f"largest deviation from the paper's Table 2: {100 * worst:.3f} %\n")
