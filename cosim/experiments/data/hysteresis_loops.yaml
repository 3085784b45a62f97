# Hysteresis loops tau vs dq over one period of a sinusoidal q (Figs. 1 and 2): a reference setting and one
# variation each of nu, delta and beta.
name: Hysteresis loops
kind: hysteresis
description: tau against dq for a sinusoidal q, reference and nu, delta, beta variations (Fig. 1), phases (Fig. 2)
amplitude: 1.0          # rad
omega: 6.283185307179586
samples_per_period: 2000
settings:
  - {name: "(a) reference", k: 10.0, beta: 0.5, delta: 0.05, nu: 0.05}
  - {name: "(b) larger nu", k: 10.0, beta: 0.5, delta: 0.05, nu: 1.0}
  - {name: "(c) larger delta", k: 10.0, beta: 0.5, delta: 1.5, nu: 0.05}
  - {name: "(d) larger beta", k: 10.0, beta: 0.9, delta: 0.05, nu: 0.05}
expect:                 # Sec. IV-A: larger nu, smaller delta and larger beta dissipate more energy
  - {name: the reference loop area is eq. (3)'s 2 k beta a^2 plus 4 nu a, where: {setting: "(a) reference"},
     metric: dissipated_energy_J, near: predicted, rtol: 0.05}
  - {name: larger nu dissipates more, where: {setting: "(b) larger nu"}, metric: dissipated_energy_J,
     min: {run: "(a) reference"}}
  - {name: larger delta dissipates less, where: {setting: "(c) larger delta"}, metric: dissipated_energy_J,
     max: {run: "(a) reference"}}
  - {name: larger beta dissipates more, where: {setting: "(d) larger beta"}, metric: dissipated_energy_J,
     min: {run: "(a) reference"}}
