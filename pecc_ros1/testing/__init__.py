"""Fakes for the tests and the simulated robot (sim_agr): sysfs trees and INA chips (fake_sysfs), a fake
nvpmodel program (fake_nvpmodel) and synthetic sweep runs (synthetic). The robot's runtime imports none."""
