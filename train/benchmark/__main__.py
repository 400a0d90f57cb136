"""``python -m train.benchmark``."""

from train.benchmark.cli import main

main()
