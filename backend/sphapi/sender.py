"""Sends tasks to the worker by name (the API never imports the solver)."""

from __future__ import annotations

from .config import Settings


class CelerySender:
    def __init__(self, settings: Settings):
        from sphworker.celery_app import PROBE_TASK, TASK_NAME, make_celery

        self.app = make_celery(settings)
        self.name = TASK_NAME
        self.probe_name = PROBE_TASK
        self.queue = settings.task_queue

    def send(self, job_id: str, attempt: int) -> None:
        self.app.send_task(self.name, args=[job_id, attempt], queue=self.queue,
                           retry=True, retry_policy={"max_retries": 3, "interval_start": 0.2, "interval_step": 0.5})

    def send_probe(self, study_id: str) -> None:
        """Queue a study's cost probe (``sphworker.tasks.probe_study``)."""
        self.app.send_task(self.probe_name, args=[study_id], queue=self.queue,
                           retry=True, retry_policy={"max_retries": 3, "interval_start": 0.2, "interval_step": 0.5})
