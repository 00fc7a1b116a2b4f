"""The RTHS benchmark closed loop with emitted controllers."""
