"""sphworker: the Celery app and the task that runs scenarios with sphcore.

``sphworker.celery_app`` is light (no numba) so the API can build a sender from it;
the solver is imported inside the task, in the forked pool process only.
"""
