"""The paper's figures (Figs. 2-17), each drawn from its scenario files.

:mod:`tetherdyn.paper.figures` holds one ``figure_N`` function per figure of the paper
and the helpers only those figures use; :mod:`tetherdyn.reproduce` runs them. The
figures of the command-line tools are in :mod:`tetherdyn.plots`.
"""
