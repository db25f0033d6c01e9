"""The run layer: simulations over cardiac cycles, ensembles, and their results.

  progress   the progress bar
  stats      summary numbers of waveforms (pressure statistics, periodicity, wave foot)
  results    the Results of a run and its files
  simulate   simulate(): cycles, periodicity, sampling
  variants   ensemble variants: scalings and their CSV file
  ensemble   simulate_ensemble(): many variants in the same kernels
  design     cohort designs and their sensitivity analysis (SALib)
  checkpoint the whole state of a run, to resume from
"""
