"""Evidence from tools that share no code with the generator: Frama-C Eva (runtime errors, ranges) and MISRA C."""
