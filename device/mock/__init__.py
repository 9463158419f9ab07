"""Simulated devices on a shared clock and world: stereo cameras that render the scene through
`render/` (cached), the LED driver, the polariser, the needle robot, the watchdog, and the fault
injector."""
