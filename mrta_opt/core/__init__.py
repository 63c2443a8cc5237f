"""The problem and its answers: instances, solutions and their one independent check, results,
statuses, errors and files. Nothing here knows any method."""
