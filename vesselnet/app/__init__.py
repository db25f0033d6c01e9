"""The application layer: the command line, figures, and the validation benchmark.

  cli     the vesselnet command (run, check, plot, bench, sweep, riemann, info)
  plot    waveform and space-time figures
  netplot the network as a picture, each vessel coloured by a quantity
  ensplot figures of a sweep: outputs per probe, outputs against parameters
  export  ParaView files (.vtp per saved time, .pvd)
  page    the self-contained results page (index.html)
  bench   validation against Boileau et al. 2015 and the whole-body networks
"""
