"""Helpers for the bad-input tests: run the CLI in-process and check the one-line refusal."""
from __future__ import annotations

from cosim.cli import main


def refused(capsys, argv: list[str], *named: str, code: int = 2) -> str:
    """Run `phd-cosim argv`; assert exit `code`, exactly one line on stderr that contains every `named` text,
    nothing on stdout; return the line."""
    capsys.readouterr()
    assert main([str(a) for a in argv]) == code
    captured = capsys.readouterr()
    err = captured.err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err and captured.out == "", (err, captured.out)
    for text in named:
        assert text in err, (text, err)
    return err
