"""The fwmg command line and the experiment pipeline: trials, results store, tables, figures."""
