"""What a person reads: PNG figures of a run (:mod:`verify.report.plots`), Markdown and
summary tables with the paper's claims against each run (:mod:`~verify.report.markdown`)
and ``tvswarm paper`` (:mod:`~verify.report.paper`)."""
