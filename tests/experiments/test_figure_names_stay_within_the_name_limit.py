"""A scenario's name becomes part of its figures' file names; a long one (400 characters) is cut with a short
hash of the whole name, so the file name (and its temporary twin) fit the 255-byte limit and names that differ
anywhere still give different files."""
from __future__ import annotations

import hashlib

import pytest

from cosim.experiments.figures import SLUG_MAX, check_distinct_figures, figure_key
from cosim.platform.output_path import TEMPORARY_EXTRA

LONGEST_FIXED = len("fig6_") + len("_inertia_invariance.png")


def test_a_400_character_name_gives_a_bounded_file_name():
    name = "N" * 400
    key = figure_key({"kind": "step", "name": name})
    slug = "n" * 400
    assert key == "n" * (SLUG_MAX - 9) + "_" + hashlib.sha256(slug.encode()).hexdigest()[:8]
    assert len(key) == SLUG_MAX and LONGEST_FIXED + len(key) + TEMPORARY_EXTRA <= 255


def test_long_names_that_differ_only_at_the_end_stay_apart():
    a, b = {"kind": "step", "name": "N" * 400 + "a"}, {"kind": "step", "name": "N" * 400 + "b"}
    assert figure_key(a) != figure_key(b)
    check_distinct_figures([(a, "a.yaml"), (b, "b.yaml")])  # no clash
    with pytest.raises(ValueError, match="the same figure files"):  # the same long name twice still clashes
        check_distinct_figures([(a, "a.yaml"), (dict(a), "c.yaml")])


def test_short_names_keep_their_slug():
    assert figure_key({"kind": "step", "name": "T.1 steps"}) == "t_1_steps"
    assert figure_key({"kind": "step", "name": "x" * SLUG_MAX}) == "x" * SLUG_MAX  # at the bound: not cut
