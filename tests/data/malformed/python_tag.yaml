!!python/object/apply:os.system ["echo pwned"]
