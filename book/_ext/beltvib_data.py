"""Sphinx extension of the book: every executed page links its data, and one archive holds all of it.

Each run of ``runs.yml`` writes its tables (CSV), ``parameters.json`` (its parameters) and ``inputs.json``
(the content hash of its inputs) into ``book/generated/<run>/``, beside the executed notebook
``book/generated/<run>.ipynb`` (``bookrun.runs``).  For every page whose source is such a notebook this
extension

* appends a section "Data" with a table of each CSV and JSON file of the run's folder, a link, and what it holds:
  the first :data:`COMMENTS_SHOWN` lines of the CSV's ``# `` header comments (a count of the others), its number of rows and its columns, each described from
  :data:`COLUMNS` (the book's column names) where the name is known;
* copies those files into the built site, at ``data/<run>/<file>`` (stable addresses a reader can cite);
* writes ``data/beltvib-data.zip``: every run's files under ``<run>/`` and a ``README.txt`` with the same
  descriptions, byte-identical for the same files (sorted members, fixed time stamps).

A page that pastes from the notebook of a run outside the table of contents (``{glue:text}`/book/generated/
<run>.ipynb::key```, e.g. a run a reader adds to ``runs.yml``) links that run's files too, after its own, each run under a line naming it.

The role ``{beltvib-data-archive}`text``` links the archive from any page (the reproduce page does).  Files
are noted as dependencies of their page, so an incremental build reads the page again when they change.
"""
from __future__ import annotations

import csv
import io
import json
import os
import re
import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from docutils import nodes

DATA_DIR = "data"                       # in the built site
ARCHIVE = "beltvib-data.zip"            # data/beltvib-data.zip
SUFFIXES = (".csv", ".json")
SECTION_TITLE = "Data"
COMMENTS_SHOWN = 2                      # header comment lines shown on the page (all of them in the file and README)
ZIP_DATE = (1980, 1, 1, 0, 0, 0)        # the earliest a zip can say: no build date in the archive

#: What the book's CSV columns hold, by name (a regular expression matched against the whole name, the
#: first match wins; {0}, {1} are its groups).  A column not listed is shown by its name alone.  Consecutive
#: columns of one family (alpha_1, alpha_2, alpha_3) are described once, by :data:`FAMILIES`.
COLUMNS = (
    (r"gamma", "transport speed γ"),
    (r"alpha_([123])", "multiple-scales amplitude α of steady state {0} where it exists (not a number elsewhere)"),
    (r"theta_([123])", "phase of steady state {0}"),
    (r"stable_([123])", "1 if steady state {0} is stable, else 0"),
    (r"Ee", "elastic parameter Eₑ"),
    (r"Ev", "viscoelastic parameter Eᵥ"),
    (r"e1", "pulley eccentricity e₁"),
    (r"r1", "pulley radius r₁"),
    (r"k", "mode number k"),
    (r"xi", "position along the span ξ"),
    (r"convention|forcing|forcing_convention", "forcing: 'derived' from the end motion, or (5) as 'printed'"),
    (r"model", "'full' (eq. 35) or 'quasi-static' stretch"),
    (r"viscous", "how the viscous coefficient is projected"),
    (r"kelvin", "Kelvin law: the paper's 'partial' or the 'material' derivative"),
    (r"stable", "1 if the state is stable, else 0"),
    (r"converged", "1 (True) if the solver converged"),
    (r"midspan", "midspan amplitude of w"),
    (r"max_alpha", "largest stable amplitude α on the speed range"),
    (r"gamma_at_max", "speed γ of that largest amplitude"),
    (r"ref_max_alpha", "largest stable amplitude α of the reference curve (Eᵥ = 0)"),
    (r"ref_gamma_at_max", "speed γ of the reference's largest amplitude"),
    (r"reduction_pct", "maximum-amplitude reduction against the reference (%)"),
    (r"reduction_Ev([0-9.]+)_pct", "maximum-amplitude reduction of Eᵥ = {0} (%)"),
    (r"paper_pct", "the reduction the paper states (%)"),
    (r"difference_pp", "computed minus stated reduction (percentage points)"),
    (r"gamma_max", "end of the speed range γₘₐₓ"),
    (r"gamma_min", "start of the speed range"),
    (r"n_gamma", "number of speeds on the range"),
    (r"varied", "the setting varied in this row"),
    (r"(ms|hb|dns)_peak", "{0} peak amplitude"),
    (r"(ms|hb|dns)_fold_lo", "{0} lower fold speed"),
    (r"(ms|hb|dns)_fold_hi", "{0} upper fold speed"),
    # the multi-mode chapter's table (multimode_table.csv)
    (r"order", "order of the multiple-scales theory (1 or 2)"),
    (r"M", "truncation M of the resonant set k, 3k, ..., (2M+1)k"),
    (r"peak", "peak midspan amplitude (over all branches)"),
    (r"lower_fold|upper_fold", "fold speed"),
    (r"n_folds", "number of folds of the curve (2 for the clean resonance)"),
    (r"(hb|dns)_(lower|upper)_fold", "{0} {1} fold speed"),
    (r"hb_([NH])", "harmonic-balance level: {0}"),
    (r"peak_rel_diff", "theory peak / HB peak - 1"),
    (r"stable_peak_rel_diff", "largest stable theory amplitude / HB peak - 1"),
    (r"(lower|upper)_diff", "theory minus HB {0} fold speed"),
    (r"goal", "accuracy goal (peak 1 %, folds 0.002): met, not met or undecided"),
)
# the methods' abbreviations, in the descriptions above
_METHODS = {"ms": "multiple-scales", "hb": "harmonic-balance", "dns": "DNS"}
_COLUMNS = tuple((re.compile(p), d) for p, d in COLUMNS)

#: One description for consecutive columns matching the same pattern of :data:`COLUMNS`.
FAMILIES = {
    r"alpha_([123])": "multiple-scales amplitude α of each steady state, up to three at one speed (not a number "
                      "where there are fewer)",
    r"theta_([123])": "the phase of each",
    r"stable_([123])": "1 where that steady state is stable, else 0",
}


def describe_columns(columns) -> list[tuple[tuple, str]]:
    """The columns in groups, each with its description: consecutive columns of one :data:`FAMILIES` pattern form
    one group, every other column a group of its own ("" where :data:`COLUMNS` does not know it)."""
    groups = []
    for name in columns:
        family = next((p for p, _ in COLUMNS if p in FAMILIES and re.fullmatch(p, name)), None)
        if family is not None and groups and groups[-1][2] == family:
            groups[-1][0].append(name)
            groups[-1][1] = FAMILIES[family]
        else:
            groups.append([[name], describe_column(name), family])
    return [(tuple(names), text) for names, text, _ in groups]

#: What the two JSON files of every run hold.
JSON_FILES = {
    "parameters.json": "the parameters of this run (the template's defaults with the overrides of runs.yml)",
    "inputs.json": "the content hash of this run's inputs (template, parameters, package source, requirements), "
                   "the key by which the build decides whether the page is up to date",
}


@dataclass(frozen=True)
class DataFile:
    """One file of a run's folder and what a reader is told about it."""

    run: str
    name: str
    comments: tuple = ()
    columns: tuple = ()
    rows: int | None = None
    note: str = ""

    @property
    def site_path(self) -> str:
        """Where the file is in the built site (POSIX, relative to the site's root)."""
        return f"{DATA_DIR}/{self.run}/{self.name}"

    def summary(self) -> str:
        """A one-paragraph plain-text description (the archive's README)."""
        parts = list(self.comments)
        if self.rows is not None:
            parts.append(f"{self.rows} rows")
        if self.columns:
            parts.append("columns: " + "; ".join(", ".join(names) + (f" ({text})" if text else "")
                                                 for names, text in describe_columns(self.columns)))
        if self.note:
            parts.append(self.note)
        return ". ".join(p.rstrip(". ") for p in parts) + ("." if parts else "")


@dataclass
class _State:
    files: dict = field(default_factory=dict)      # docname -> tuple of DataFile


def describe_column(name: str) -> str:
    """What the CSV column ``name`` holds ("" if it is not in :data:`COLUMNS`)."""
    for pattern, text in _COLUMNS:
        m = pattern.fullmatch(name)
        if m:
            return text.format(*(_METHODS.get(g, g) for g in m.groups()))
    return ""


def read_csv_header(path) -> tuple[tuple, tuple, int]:
    """The ``# `` comment lines, the column names and the number of data rows of the CSV at ``path``."""
    comments, columns, rows = [], (), 0
    with open(path, encoding="utf-8", newline="") as fh:
        header_seen = False
        for line in fh:
            if not header_seen:
                if line.startswith("#"):
                    text = line[1:].strip()
                    if text:
                        comments.append(text)
                    continue
                columns = tuple(next(csv.reader([line])))
                header_seen = True
            elif line.strip():
                rows += 1
    return tuple(comments), columns, rows


def run_files(folder, run: str) -> tuple:
    """The :class:`DataFile` of every CSV and JSON file directly in ``folder`` (sorted by name)."""
    folder = Path(folder)
    out = []
    if not folder.is_dir():
        return ()
    for path in sorted(folder.iterdir(), key=lambda p: p.name):
        if not path.is_file() or path.suffix.lower() not in SUFFIXES or path.name.startswith("."):
            continue
        if path.suffix.lower() == ".csv":
            comments, columns, rows = read_csv_header(path)
            out.append(DataFile(run, path.name, comments, columns, rows))
        else:
            out.append(DataFile(run, path.name, note=JSON_FILES.get(path.name, "JSON")))
    return tuple(out)


def data_folder(srcdir, source_path) -> Path | None:
    """The folder of a run's files for the page whose source is ``source_path`` (``<run>.ipynb`` -> ``<run>/``)."""
    source_path = Path(source_path)
    if source_path.suffix != ".ipynb":
        return None
    folder = source_path.with_suffix("")
    return folder if folder.is_dir() else None


_PASTED_FROM = re.compile(r"\{glue(?::[a-z]+)?\}`/?([^`:]+)\.ipynb::")


def companion_runs(srcdir, source_path, found_docs) -> list[str]:
    """The runs outside the table of contents (not in ``found_docs``) whose notebooks the page at
    ``source_path`` pastes from and that have a data folder beside it, in the order of first paste."""
    source_path = Path(source_path)
    text = source_path.read_text(encoding="utf-8")
    out = []
    for rel in dict.fromkeys(m.group(1) for m in _PASTED_FROM.finditer(text)):
        docname = rel.lstrip("/")
        folder = Path(srcdir, docname)
        if docname not in found_docs and folder.parent == source_path.parent and folder.is_dir():
            out.append(folder.name)
    return out


# --------------------------------------------------------------------------------------------------
# the section on the page


def _link(site_path: str, text: str, literal: bool = True) -> nodes.Node:
    """A link to a file of the built site's data: its address relative to the page is set per builder, at
    doctree-resolved (``refuri`` holds the address from the site's root until then)."""
    ref = nodes.reference("", "", internal=False, refuri=site_path, beltvib_data=site_path,
                          classes=["beltvib-data-link"])
    ref += nodes.literal(text, text) if literal else nodes.Text(text)
    return ref


def _column_list(columns, lead: str = "Columns: ") -> nodes.Node:
    para = nodes.inline(classes=["beltvib-data-columns"])
    para += nodes.Text(lead)
    for i, (names, text) in enumerate(describe_columns(columns)):
        if i:
            para += nodes.Text("; ")
        for j, name in enumerate(names):
            if j:
                para += nodes.Text(", ")
            para += nodes.literal(name, name)
        if text:
            para += nodes.Text(f" ({text})")
    para += nodes.Text(".")
    return para


def _file_paragraph(f: DataFile, columns: bool) -> nodes.paragraph:
    para = nodes.paragraph()
    para += _link(f.site_path, f.name)
    if f.rows is not None:
        para += nodes.Text(f" ({f.rows} rows)")
    if f.note:
        para += nodes.Text(f": {f.note}.")
    if f.comments:
        shown = " ".join(f.comments[:COMMENTS_SHOWN])
        para += nodes.Text(" ")
        para += nodes.literal(shown, shown, classes=["beltvib-data-comment"])
        if len(f.comments) > COMMENTS_SHOWN:
            more = len(f.comments) - COMMENTS_SHOWN
            para += nodes.Text(f" (and {more} more header line{'s' if more > 1 else ''} in the file)")
    if columns and f.columns:
        para += nodes.Text(" ")
        para += _column_list(f.columns)
    return para


def _groups(files) -> list[list]:
    """The CSV files with the same columns, together wherever they stand in the run's folder (their columns are
    described once); the groups in the order of their first file, a file without columns on its own."""
    out, by_columns = [], {}
    for f in files:
        if f.columns and f.columns in by_columns:
            by_columns[f.columns].append(f)
            continue
        out.append([f])
        if f.columns:
            by_columns[f.columns] = out[-1]
    return out


def _entry(*children) -> nodes.entry:
    entry = nodes.entry()
    para = nodes.paragraph()
    for child in children:
        para += child
    entry += para
    return entry


def _file_cell(f: DataFile) -> nodes.entry:
    children = [_link(f.site_path, f.name)]
    if f.rows is not None:
        children.append(nodes.Text(f" ({f.rows} rows)"))
    return _entry(*children)


def _holds_cell(f: DataFile, columns=None, lead: str = "Columns: ") -> nodes.entry:
    """What the file holds: its note (JSON), its first header lines, and the columns where given."""
    para = _file_paragraph(f, columns=False)
    children = list(para.children)[1:]                  # without the link (the first cell) ...
    if f.rows is not None:
        children = children[1:]                          # ... and the row count
    if children and isinstance(children[0], nodes.Text) and children[0].astext().startswith(": "):
        children[0] = nodes.Text(children[0].astext()[2:])
    if columns:
        if children:
            children.append(nodes.Text(" "))
        children.append(_column_list(columns, lead=lead))
    return _entry(*children)


def _files_table(files) -> nodes.table:
    """One row per file: the link with its rows, then what it holds; files with the same columns describe them
    once, in the row of the first of them."""
    table = nodes.table(classes=["beltvib-data-files"])
    group = nodes.tgroup(cols=2)
    table += group
    for width in (30, 70):
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    head += nodes.row("", _entry(nodes.Text("File")), _entry(nodes.Text("What it holds")))
    group += head
    body = nodes.tbody()
    for members in _groups(files):
        for i, f in enumerate(members):
            if len(members) == 1:
                holds = _holds_cell(f, f.columns)
            elif i == 0:
                holds = _holds_cell(f, f.columns, lead=f"Columns of these {len(members)} files: ")
            else:
                holds = _holds_cell(f, None)
                holds.children[0] += nodes.Text(" (the columns of " if holds.astext() else "(the columns of ")
                holds.children[0] += nodes.literal(members[0].name, members[0].name)
                holds.children[0] += nodes.Text(")")
            body += nodes.row("", _file_cell(f), holds)
    group += body
    return table


def data_section(files, docname: str) -> nodes.section:
    """The section "Data" of a page: a table of the run's files, then the archive of the whole book."""
    section = nodes.section(ids=["data-of-this-page"], names=["data of this page"], classes=["beltvib-data"])
    section += nodes.title(SECTION_TITLE, SECTION_TITLE)
    intro = nodes.paragraph()
    intro += nodes.Text("This run's files. Every run's: ")   # short: the same on every page
    intro += _link(f"{DATA_DIR}/{ARCHIVE}", ARCHIVE)
    intro += nodes.Text(".")
    section += intro
    runs = list(dict.fromkeys(f.run for f in files))
    for run in runs:
        if len(runs) > 1:
            para = nodes.paragraph()
            para += nodes.Text("The files of the run ")
            para += nodes.literal(run, run)
            para += nodes.Text(":")
            section += para
        section += _files_table([f for f in files if f.run == run])
    return section


def add_data_section(doctree: nodes.document, files, docname: str) -> bool:
    """Append the section "Data" to the page's first top-level section (to the document if it has none)."""
    if not files:
        return False
    top = next((s for s in doctree.children if isinstance(s, nodes.section)), None)
    (top if top is not None else doctree).append(data_section(files, docname))
    return True


# --------------------------------------------------------------------------------------------------
# Sphinx events


def _state(env) -> _State:
    if not hasattr(env, "beltvib_data"):
        env.beltvib_data = _State()
    return env.beltvib_data


def on_doctree_read(app, doctree) -> None:
    env = app.env
    folder = data_folder(app.srcdir, env.doc2path(env.docname))
    if folder is None:
        return
    files = run_files(folder, folder.name)
    for other in companion_runs(app.srcdir, env.doc2path(env.docname), env.found_docs):
        files += run_files(folder.parent / other, other)
    _state(env).files[env.docname] = files
    for f in files:
        env.note_dependency(str(folder.parent / f.run / f.name))
    add_data_section(doctree, files, env.docname)


def on_purge_doc(app, env, docname) -> None:
    _state(env).files.pop(docname, None)


def on_merge_info(app, env, docnames, other) -> None:
    for docname in docnames:
        if docname in _state(other).files:
            _state(env).files[docname] = _state(other).files[docname]


def on_doctree_resolved(app, doctree, docname) -> None:
    from sphinx.util.osutil import relative_uri

    base = app.builder.get_target_uri(docname)
    for ref in doctree.findall(nodes.reference):
        if "beltvib_data" in ref:
            ref["refuri"] = relative_uri(base, ref["beltvib_data"])


def archive_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    """``{beltvib-data-archive}`text```: a link to the archive of all the book's data."""
    return [_link(f"{DATA_DIR}/{ARCHIVE}", text or ARCHIVE, literal=False)], []


def write_archive(target, srcdir, runs: dict) -> Path:
    """Write the zip of every run's files (``runs``: run name -> its :class:`DataFile` tuple) to ``target``.

    Members are ``README.txt`` and ``<run>/<file>`` in sorted order, with a fixed time stamp and mode, so the
    archive's bytes depend on the files alone."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    readme = io.StringIO()
    readme.write("The data of the book beltvib: every run's tables (CSV) and parameters (JSON).\n"
                 "One folder per run (the page of the same name); CSV files start with '#' comment lines,\n"
                 "then a header row; NaN marks a value that does not exist (e.g. a steady state absent at a speed).\n")
    for run in sorted(runs):
        readme.write(f"\n{run}/\n")
        for f in runs[run]:
            readme.write(f"  {f.name}: {f.summary()}\n")
    members = [("README.txt", readme.getvalue().encode("utf-8"))]
    for run in sorted(runs):
        for f in runs[run]:
            members.append((f"{run}/{f.name}", (Path(srcdir) / run / f.name).read_bytes()))
    tmp = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(tmp, "w") as zf:
        for name, data in members:
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            info.create_system = 3
            zf.writestr(info, data)
    os.replace(tmp, target)
    return target


def on_build_finished(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    site = Path(app.outdir) / DATA_DIR
    runs = {}
    for docname, files in sorted(_state(app.env).files.items()):
        folder = data_folder(app.srcdir, app.env.doc2path(docname)) if files else None
        if folder is None:
            continue
        for run in dict.fromkeys(f.run for f in files):    # the page's run, then the runs it shows beside it
            runs[run] = tuple(f for f in files if f.run == run)
            (site / run).mkdir(parents=True, exist_ok=True)
            for f in runs[run]:
                shutil.copyfile(folder.parent / run / f.name, site / run / f.name)
    if runs:   # from the copies: data/<run>/<file>
        write_archive(site / ARCHIVE, site, runs)


def setup(app):
    app.add_role("beltvib-data-archive", archive_role)
    # after the run-sections extension (450) removed what a run did not compute, before the toc collector (500)
    app.connect("doctree-read", on_doctree_read, priority=460)
    app.connect("env-purge-doc", on_purge_doc)
    app.connect("env-merge-info", on_merge_info)
    app.connect("doctree-resolved", on_doctree_resolved)
    app.connect("build-finished", on_build_finished)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
