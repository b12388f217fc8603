"""The scenario key table is regenerated between its markers, and the shipped doc is current."""

from __future__ import annotations

from legvs import scenario_schema_markdown
from studies import scenario_docs


def test_only_the_text_between_the_markers_is_replaced():
    text = f"intro\n{scenario_docs.START}stale table\n{scenario_docs.END}\nrest\n"
    new = scenario_docs.render(text)
    assert (
        new
        == f"intro\n{scenario_docs.START}{scenario_schema_markdown()}{scenario_docs.END}\nrest\n"
    )
    assert scenario_docs.render(new) == new


def test_the_check_fails_on_a_stale_doc(tmp_path):
    doc = tmp_path / "scenarios.md"
    doc.write_text(f"{scenario_docs.START}old\n{scenario_docs.END}")
    assert not scenario_docs.is_current(doc)
    doc.write_text(scenario_docs.render(doc.read_text()))
    assert scenario_docs.is_current(doc)
