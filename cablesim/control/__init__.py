"""The control laws, their gains and the stability of the loop they close."""
