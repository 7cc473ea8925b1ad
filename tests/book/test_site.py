"""The rendered book (make book): every chapter linked from the index, images embedded, glossary complete."""
from pathlib import Path
import re
import shutil

from photolib.book import site

NOTEBOOKS = Path(__file__).resolve().parent.parent.parent / "notebooks"


def test_the_index_links_every_chapter_in_both_tracks():
    found = site.chapters(NOTEBOOKS)
    assert [p.name for _, p, _ in found] != [] and len(found) == len(list(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")))
    index = site.index_page(found)
    links = re.findall(r'href="([^"]+)\.html"', index)
    for _, path, title in found:
        assert path.stem in links, f"index.html does not link {path.name}"
        assert title and not title.startswith("#")
    short = index.split("<h2>Full track</h2>")[0]
    assert all(f"{n}_" in short for n in site.SHORT_TRACK)
    assert "glossary" in links and "references" in links


def test_the_glossary_covers_the_course_terms():
    required = ("datum defect", "inner constraints", "redundancy", "redundancy number", "cofactor matrix",
                "Gauss-Helmert model", "bordered normal equations", "w-test", "MDB", "determinability")
    assert set(required) <= set(site.GLOSSARY)
    page = site.glossary_page()
    assert all(term in page for term in required) and "<table>" in page
    assert len(site.REFERENCES) >= 9 and "Baarda" in site.references_page()


def test_chapters_render_with_embedded_figures_and_navigation(tmp_path):
    source = tmp_path / "notebooks"
    source.mkdir()
    for name in ("10_distances_and_scale.ipynb", "20_bundle_without_control.ipynb"):
        shutil.copy(NOTEBOOKS / name, source / name)
    written = site.build(tmp_path / "book", source)
    assert sorted(p.name for p in written) == ["10_distances_and_scale.html", "20_bundle_without_control.html",
                                               "glossary.html", "index.html", "references.html"]
    first = (tmp_path / "book" / "10_distances_and_scale.html").read_text()
    assert "data:image/png;base64," in first
    assert not re.search(r'<img[^>]+src="(?!data:)', first), "an image is not embedded"
    assert 'href="20_bundle_without_control.html"' in first and 'href="index.html"' in first
