"""A virtual robot that makes data: a seeded robot with machining errors and actuators with memory,
its measurement protocols, the exercise cycles and how far a calibration's commands bring it along them."""
