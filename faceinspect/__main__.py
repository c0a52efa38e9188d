if __name__ == "__main__":  # spawned workers (process pools, Dask's nannies) import this module again
    from faceinspect.engine.processes import end_with_starter

    # first, before the slow imports: 'faceinspect serve' starts each tab's inspector this way,
    # naming itself, and the tab must die with it even if it is killed while the tab starts
    end_with_starter()
    from faceinspect.cli.main import main

    raise SystemExit(main())
