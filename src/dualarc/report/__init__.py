"""Reports: a study run (:class:`dualarc.studies.study.StudyRun`) written as a folder.

:func:`dualarc.report.render.write_report` writes ``index.html`` (self-contained, readable
offline), ``report.md``, ``tables/*.csv``, ``figures/*.png`` and ``config.json``.  The figures
(:mod:`dualarc.report.figures`) need matplotlib (the optional extra ``plot``); without it the
report is still written and says that the figures were skipped.
"""
