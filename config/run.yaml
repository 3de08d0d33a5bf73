# cogmap run itself: crash recovery. Every region writes a recovery checkpoint after frames
# N-1, 2N-1, ... (OUT/state/recovery, the newest two); when a process dies, all restart from the
# newest frame every region has, and the player sends the frames after it again.
# Measured on the e2e city (half res, 640 frames): see README, "Recovery from a crash".
checkpoint_every: 50   # frames; 0: no checkpoints, a death ends the run
max_deaths: 3          # the third death of one process ends the run with its reason
stall_timeout: 10.0    # s without Health (sent every second) from a live process: it is named,
                       # killed and restarted as a death (SIGSTOP, a hang)
