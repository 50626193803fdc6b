"""mtqlib: the code of launch/mtq, the one launcher of mtqwale (cli.main() is
its entry point; the modules go by concern)."""
