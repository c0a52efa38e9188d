from faceinspect.cli.main import main

if __name__ == "__main__":  # spawned workers (process pools, Dask's nannies) import this module again
    raise SystemExit(main())
