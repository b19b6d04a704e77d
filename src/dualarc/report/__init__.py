"""Reports: a study run (:class:`dualarc.studies.study.StudyRun`) written as a folder.

:func:`dualarc.report.render.write_report` writes ``index.html`` (self-contained, readable
offline), ``report.md``, ``tables/*.csv``, ``figures/*.png`` and ``config.json``.  The figures
(:mod:`dualarc.report.figures`) need matplotlib (the optional extra ``plot``); without it the
report is still written and says that the figures were skipped.

The report is one list of blocks (:mod:`dualarc.report.document`: the document model and the
number format), built section by section (:mod:`dualarc.report.sections`, its tables laid out by
:mod:`dualarc.report.table_views`) and rendered to HTML and Markdown by
:mod:`dualarc.report.render`.
"""
