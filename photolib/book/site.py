"""The rendered book: the notebooks as a static HTML site, readable offline (``make book``).

``python -m photolib.book.site [OUT]`` renders every notebook of notebooks/ with
its stored outputs (nbconvert's HTML exporter, figures embedded as data URIs)
into OUT (default build/book/): one page per chapter with links to the
previous and next chapter, an index with the reading order (a short track
and the full track), a glossary with the notation table, and the references
cited in the chapters.  Nothing is executed: the pages show exactly what
strict nbval checks.  The pinned jupyter stack's nbconvert is used because
it is already needed to execute the book; no other book builder earns a
place.
"""
import html
from pathlib import Path
import re
import sys

import nbformat
from nbconvert import HTMLExporter

__all__ = ["CHAPTERS", "SHORT_TRACK", "GLOSSARY", "NOTATION", "REFERENCES", "build"]

ROOT = Path(__file__).resolve().parent.parent.parent

#: the parts of the book, in reading order
PARTS = (("Foundations", ("00", "01")), ("The sequential system, Eq. (1)-(25)", ("10", "11", "12", "13", "14", "15")),
         ("The simultaneous system, Eq. (26)-(54)", ("20", "21", "22", "23", "24", "25", "26")),
         ("Today's practice and your own data", ("30", "40")))

#: the short track: one pass through both systems and a whole mission (a two-week course)
SHORT_TRACK = ("00", "10", "11", "12", "15", "20", "21", "22", "26")

GLOSSARY = {
    "datum defect": "The number of parameters of the object-space frame (of the seven of Eq. (1): scale, three "
                    "rotations, three translations) that the observations do not determine. A bundle of "
                    "photographs without control has a datum defect of seven (chapter 20).",
    "inner constraints": "The datum of minimum trace of the cofactor matrix of the points: the seven conditions "
                         "that the mean of the points does not move, rotate or change scale in a correction "
                         "(chapter 20). They fix the datum without holding any point.",
    "minimal constraints": "Exactly as many held parameters (a point, a photo's position, a distance) as the "
                           "datum defect, in directions the observations do not determine.",
    "redundancy": "r = n - u + c: observations minus unknowns plus independent constraints; the degrees of "
                  "freedom of the adjustment and the divisor of the a posteriori variance factor.",
    "redundancy number": "r_i = (Q_vv P)_ii, the share of observation i's error that shows in its own residual "
                         "(0: not controlled, 1: fully controlled). The redundancy numbers sum to r.",
    "cofactor matrix": "Q = N^-1 (or the corresponding block of the inverse of the bordered normal equations): "
                       "the covariance of the unknowns divided by the variance factor sigma0^2.",
    "Gauss-Markov model": "Observations as explicit functions of the unknowns, l + v = f(x): the collinearity "
                          "equations of the bundle, Eq. (26).",
    "Gauss-Helmert model": "Conditions between observations and unknowns, f(l + v, x) = 0, linearized as "
                           "A v + B dx + w = 0: the sequential system, Eq. (1)-(25), where model coordinates "
                           "are observed (chapters 10-15).",
    "bordered normal equations": "The normal equations of least squares with constraints C dx + F = 0, bordered "
                                 "by C and solved for the corrections and the Lagrange multipliers k: "
                                 "[N C^T; C 0][dx; k] = [-u; -F] (chapter 22, the paper's appendix).",
    "constraint": "A condition held exactly, without observational error (planes, lines, Eq. (33)-(46)); it "
                  "enters the bordered normal equations.",
    "observed condition": "A condition that carries an observation with a standard deviation (distances, "
                          "angles, Eq. (27)-(32), (47)-(49)); it enters the normal equations with a weight.",
    "w-test": "Baarda's test statistic w_i = v_i / (sigma_i sqrt(r_i)) of one observation, standard normal "
              "without a blunder; data snooping flags |w_i| beyond the critical value of alpha0.",
    "data snooping": "Testing each observation for a blunder with its w-test (Baarda 1968); iterative "
                     "snooping removes the largest and re-adjusts.",
    "MDB": "The minimal detectable bias, delta0 sigma_i / sqrt(r_i): the smallest blunder the w-test finds with "
           "power beta0 at level alpha0 (internal reliability).",
    "determinability": "Whether the control determines a parameter: a parameter is determined when no "
                       "direction of the null space of the normal equations moves it (chapters 15, 22).",
    "relative control": "Knowledge about the object that is not a coordinate: a distance, a plane or line of "
                        "known orientation, an angle, a shape (Mikhail 1970).",
    "absolute orientation": "The seven-parameter similarity transformation, Eq. (1), of a relatively oriented "
                            "model into the object frame.",
}

NOTATION = (
    ("x, y", "photo coordinates (Eq. (26)); in the project file in mm or px"),
    ("f, x0, y0", "principal distance and principal point"),
    ("X, Y, Z", "object coordinates; Z up"),
    ("Xc, Yc, Zc (Cx, Cy, Cz)", "camera station; the translation of Eq. (1)"),
    ("omega, phi, kappa", "rotation angles, R = R_kappa R_phi R_omega (passive)"),
    ("s", "scale of Eq. (1)"),
    ("R", "rotation matrix"),
    ("A, B", "design matrices of observations and unknowns (Gauss-Helmert: A v + B dx + w = 0)"),
    ("C, F", "constraint matrix and misclosure of C dx + F = 0"),
    ("k", "Lagrange multipliers of the constraints"),
    ("N", "normal-equation matrix"),
    ("W = P", "weight matrix, the inverse of the cofactor matrix of the observations"),
    ("v", "residuals"),
    ("sigma0, s0", "a priori and a posteriori standard deviation of unit weight"),
    ("Q_xx, Q_vv", "cofactor matrices of the unknowns and of the residuals"),
    ("r, r_i", "redundancy and redundancy numbers"),
    ("w_i", "Baarda's w-statistic"),
    ("alpha0, beta0, delta0", "level and power of the w-test, and its non-centrality"),
)

REFERENCES = (
    ("Mikhail 1970", "E. M. Mikhail (1970). Relative control for extraterrestrial work. "
                     "Photogrammetric Engineering 36(4), 381-396.", "every chapter"),
    ("Mikhail, Bethel & McGlone 2001", "E. M. Mikhail, J. S. Bethel, J. C. McGlone (2001). Introduction to "
                                       "Modern Photogrammetry. Wiley.", "00, 01, 10-15, 20-22, 26, 30"),
    ("Förstner & Wrobel 2016", "W. Förstner, B. P. Wrobel (2016). Photogrammetric Computer Vision. Springer.",
     "00, 01, 11, 13, 15, 20, 22-26, 30"),
    ("McGlone 2013", "J. C. McGlone (ed.) (2013). Manual of Photogrammetry, 6th ed. ASPRS.", "00, 01, 20, 40"),
    ("Wolf, Dewitt & Wilkinson 2014", "P. R. Wolf, B. A. Dewitt, B. E. Wilkinson (2014). Elements of "
                                      "Photogrammetry with Applications in GIS, 4th ed. McGraw-Hill.",
     "00, 01, 10-15, 20"),
    ("Luhmann et al. 2020", "T. Luhmann, S. Robson, S. Kyle, J. Boehm (2020). Close-Range Photogrammetry and 3D "
                            "Imaging, 3rd ed. De Gruyter.", "00, 14, 21, 25, 26, 30, 40"),
    ("Baarda 1968", "W. Baarda (1968). A Testing Procedure for Use in Geodetic Networks. Netherlands Geodetic "
                    "Commission, Publications on Geodesy 2(5).", "21, 24, 26, 40"),
    ("Triggs et al. 2000", "B. Triggs, P. McLauchlan, R. Hartley, A. Fitzgibbon (2000). Bundle adjustment - a "
                           "modern synthesis. Vision Algorithms: Theory and Practice, LNCS 1883, 298-372.",
     "20, 22, 26, 30"),
    ("Ghilani 2017", "C. D. Ghilani (2017). Adjustment Computations: Spatial Data Analysis, 6th ed. Wiley.",
     "10-15, 20-24"),
    ("Agarwal et al. 2010", "S. Agarwal, N. Snavely, S. M. Seitz, R. Szeliski (2010). Bundle adjustment in the "
                            "large. ECCV 2010, LNCS 6312, 29-42.", "the BAL data (data/bal/)"),
)

STYLE = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.45}"
         "nav{margin:1em 0;padding:0.5em 0;border-bottom:1px solid #ddd}nav a{margin-right:1.5em}"
         "table{border-collapse:collapse}th,td{border:1px solid #ccc;padding:0.25em 0.6em;vertical-align:top}"
         "dt{font-weight:bold;margin-top:0.6em}")


def chapters(notebooks=ROOT / "notebooks"):
    """[(number, path, title)] of the notebooks, in reading order (the order of :data:`PARTS`, then any other)."""
    found = {p.name[:2]: p for p in sorted(Path(notebooks).glob("[0-9][0-9]_*.ipynb"))}
    order = [n for _, numbers in PARTS for n in numbers if n in found]
    order += [n for n in found if n not in order]
    return [(n, found[n], title_of(found[n])) for n in order]


def title_of(path):
    """The first Markdown heading of a notebook (its chapter title)."""
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type == "markdown":
            match = re.search(r"^#\s+(.+)$", cell.source, re.M)
            if match:
                return match.group(1).strip()
    return Path(path).stem


def page(title, body):
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{STYLE}</style></head><body>{body}</body></html>\n")


def index_page(found):
    titles = {n: (path, title) for n, path, title in found}
    link = lambda n: f'<a href="{titles[n][0].stem}.html">{n} {html.escape(titles[n][1])}</a>'  # noqa: E731
    body = ["<h1>photolib: relative control for extraterrestrial photogrammetry</h1>",
            "<p>The teaching book of photolib, the reference implementation of E. M. Mikhail (1970), "
            "<i>Relative Control for Extraterrestrial Work</i>. Every chapter is a notebook, executed and "
            "checked under strict nbval; these pages show its stored results.</p>",
            '<p><a href="glossary.html">Glossary and notation</a> · <a href="references.html">References</a></p>',
            "<h2>Short track</h2><p>One pass through both systems and a whole mission:</p><ol>"]
    body += [f"<li>{link(n)}</li>" for n in SHORT_TRACK if n in titles] + ["</ol><h2>Full track</h2>"]
    placed = set()
    for part, numbers in PARTS:
        present = [n for n in numbers if n in titles]
        if present:
            body.append(f"<h3>{html.escape(part)}</h3><ol>" + "".join(f"<li>{link(n)}</li>" for n in present)
                        + "</ol>")
            placed |= set(present)
    rest = [n for n in titles if n not in placed]
    if rest:
        body.append("<h3>Further chapters</h3><ol>" + "".join(f"<li>{link(n)}</li>" for n in rest) + "</ol>")
    return page("photolib book", "\n".join(body))


def glossary_page():
    terms = "".join(f"<dt>{html.escape(t)}</dt><dd>{html.escape(d)}</dd>" for t, d in sorted(GLOSSARY.items()))
    rows = "".join(f"<tr><td>{html.escape(s)}</td><td>{html.escape(m)}</td></tr>" for s, m in NOTATION)
    return page("Glossary and notation", f'<nav><a href="index.html">index</a></nav><h1>Glossary</h1><dl>{terms}'
                f"</dl><h1>Notation</h1><table><tr><th>symbol</th><th>meaning</th></tr>{rows}</table>")


def references_page():
    rows = "".join(f"<tr><td>{html.escape(key)}</td><td>{html.escape(text)}</td><td>{html.escape(where)}</td>"
                   "</tr>" for key, text, where in REFERENCES)
    return page("References", '<nav><a href="index.html">index</a></nav><h1>References</h1>'
                f"<table><tr><th></th><th>reference</th><th>cited in chapters</th></tr>{rows}</table>")


def chapter_page(exporter, path, previous, following):
    """One chapter as HTML with its stored outputs, images embedded, and a navigation bar at the top."""
    body, _ = exporter.from_notebook_node(nbformat.read(path, as_version=4))
    links = ['<a href="index.html">index</a>']
    if previous:
        links.append(f'<a href="{previous.stem}.html">previous: {html.escape(previous.stem)}</a>')
    if following:
        links.append(f'<a href="{following.stem}.html">next: {html.escape(following.stem)}</a>')
    nav = f'<nav style="font-family:sans-serif;margin:1em">{" ".join(links)}</nav>'
    return re.sub(r"(<body[^>]*>)", lambda m: m.group(1) + nav, body, count=1)


def build(out=ROOT / "build" / "book", notebooks=ROOT / "notebooks"):
    """Render the book into ``out``; the list of files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    found = chapters(notebooks)
    exporter = HTMLExporter(template_name="lab", embed_images=True)
    written = []
    for k, (_, path, _) in enumerate(found):
        previous = found[k - 1][1] if k else None
        following = found[k + 1][1] if k + 1 < len(found) else None
        target = out / f"{path.stem}.html"
        target.write_text(chapter_page(exporter, path, previous, following), encoding="utf-8")
        written.append(target)
    for name, text in (("index.html", index_page(found)), ("glossary.html", glossary_page()),
                       ("references.html", references_page())):
        (out / name).write_text(text, encoding="utf-8")
        written.append(out / name)
    return written


if __name__ == "__main__":
    files = build(*(sys.argv[1:2] or []))
    print(f"wrote {len(files)} pages into {files[0].parent}")
