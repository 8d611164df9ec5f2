from wheeliekit.cli import run

run()
