"""Command-line rows of the twin (see studio/cli.py)."""

from sim.configs import Command

COMMANDS = [
    Command(
        name="bench sim",
        config="sim.bench:BenchSimConfig",
        run="sim.bench:run",
        help="step rates, episode real-time factor and scripted demo success of the twin "
        "(--fuzz N: crashes under random and adversarial actions)",
    ),
]
