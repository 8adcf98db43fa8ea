"""The imperfections of real hardware (`hardware:` in a scenario): drives, encoders, friction,
quantisation, sensor imperfections, model error and the realistic profile."""
