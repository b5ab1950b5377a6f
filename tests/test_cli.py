"""The console command: every subcommand registers and has --help."""

import pytest

COMMANDS = ["bench", "connect", "demo", "diagnose", "import", "model", "simulate", "view"]


def test_help_lists_every_subcommand(hiro_cli):
    r = hiro_cli("--help")
    assert r.returncode == 0
    for c in COMMANDS:
        assert f"    {c} " in r.stdout or f"    {c}\n" in r.stdout, c


@pytest.mark.parametrize("cmd", COMMANDS)
def test_subcommand_help(hiro_cli, cmd):
    r = hiro_cli(cmd, "--help")
    assert r.returncode == 0 and r.stdout.startswith("usage: hiro " + cmd)
