"""Many runs and what they prove: one scene run with its files and report (``runner``), batches from Excel case
tables (``batch``, ``table``), convergence studies (``convergence``), the validation against experiments
(``validate``, ``wave_validation``) and the benchmarks (``bench``).

Floor 4: below only the command line (``landsurge.cli``)."""
