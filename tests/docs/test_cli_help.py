"""``skyduel --help`` and every verb's help say what the command does and show an example."""

from __future__ import annotations

import argparse

import pytest

from skyduel.cli import build_parser


def _verbs(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The verb parsers of the top-level parser."""
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_top_level_help_is_for_users() -> None:
    """The top-level help describes the tool and lists examples, not the implementation."""
    parser = build_parser()
    text = parser.format_help()
    assert "add_parser" not in text and "subcommand module" not in text
    assert "examples:" in text and "skyduel run" in text
    assert {"run", "train", "evaluate", "report", "compare", "fly", "sweep"} <= set(_verbs(parser))


@pytest.mark.parametrize("verb", sorted(_verbs(build_parser())))
def test_each_verb_has_a_description_and_an_example(verb: str) -> None:
    """Each verb's help has a one-line summary, a description and an example that names the verb."""
    parser = _verbs(build_parser())[verb]
    assert parser.description and len(parser.description) > 80, verb
    assert "``" not in parser.description  # no docstring markup in user-facing help
    assert parser.epilog and parser.epilog.startswith("example"), verb
    assert f"skyduel {verb} " in parser.epilog
    examples = [line.strip() for line in parser.epilog.splitlines() if line.strip().startswith("skyduel ")]
    parsed = build_parser().parse_args(examples[0].split()[1:])  # the first example parses
    assert parsed.command == verb
