"""`drivedyn reproduce CHAPTER --out DIR`: regenerate a chapter's figures and a report.

Each chapter is a module ``drivedyn.reproduce.chN`` exposing ``run(out_dir) -> list[str]`` (the
report's lines); they are imported only when asked for.
"""

from __future__ import annotations

import importlib
import inspect

import click

from ..errors import InputError

__all__ = ["CHAPTERS", "reproduce_command", "run_chapter"]

CHAPTERS = ("ch2", "ch3", "ch4")


def run_chapter(chapter: str, out_dir, **options) -> list[str]:
    """Run one chapter's reproduction; InputError for an unknown or not yet available chapter.

    ``options`` the chapter's ``run`` does not accept are dropped (chapters differ in options).
    """
    if chapter not in CHAPTERS:
        raise InputError("CHAPTER", chapter, f"one of {list(CHAPTERS)}")
    try:
        module = importlib.import_module(f"{__name__}.{chapter}")
    except ModuleNotFoundError as e:
        if e.name != f"{__name__}.{chapter}":
            raise
        raise InputError("CHAPTER", chapter, "a chapter whose reproduction is available (not available yet)") from None
    run = getattr(module, "run", None)
    if run is None:
        raise InputError("CHAPTER", chapter, "a chapter whose reproduction is available (not available yet)")
    accepted = inspect.signature(run).parameters
    return run(out_dir, **{k: v for k, v in options.items() if k in accepted})


@click.command("reproduce")
@click.argument("chapter", type=click.Choice(CHAPTERS))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Folder for the figures and report.md.")
@click.option("--points", type=int, default=None, help="Sweep resolution (ch2: values per sweep, default 50).")
@click.option("--quiet", is_flag=True, help="No progress on stderr.")
def reproduce_command(chapter: str, out_dir: str, points: int | None, quiet: bool) -> None:
    """Regenerate the figures of CHAPTER (PNG) and DIR/report.md comparing with the dissertation."""
    from ..guards import check_output_dir

    check_output_dir("--out", out_dir)
    options: dict = {"progress": not quiet}
    if points is not None:
        if points < 6:
            raise InputError("--points", points, "an integer >= 6")
        options["points"] = points
    # input errors leave through the drivedyn group: one line on stderr, exit code 2
    run_chapter(chapter, out_dir, **options)  # everything it writes goes under out_dir
    click.echo(summary(chapter, out_dir))


def summary(chapter: str, out_dir) -> str:
    """One line for the terminal: what was written where, and the verdicts of claims.json if any."""
    import json
    from pathlib import Path

    out = Path(out_dir)
    figures = len(list(out.glob("*.png")))
    line = f"{chapter}: {figures} figures and report.md written to {out}/"
    claims_file = out / "claims.json"
    if claims_file.is_file():
        try:
            claims = json.loads(claims_file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return line
        if isinstance(claims, dict):
            claims = claims.get("claims", [])
        holds = [c.get("holds") for c in claims if isinstance(c, dict)]
        line += (f"; claims: {holds.count(True)} hold, {holds.count(False)} do not, "
                 f"{sum(h is None for h in holds)} not checked (claims.json)")  # fmt: skip
    return line
