"""Intents: what a person wants, as data (goal + constraints with thresholds).

``instruction --compile_instruction (offline) / LLMIntentCompiler--> Intent --task_from_intent--> TaskSpec``;
feedback revises it (:func:`edit_intent`); :func:`check_intent` refuses impossible ones.
"""
from prism.intent.check import IntentConflictError, check_intent, intent_conflicts, intent_notes
from prism.intent.parse import compile_instruction, edit_intent
from prism.intent.schema import CONSTRAINT_KINDS, GOAL_KINDS, Intent, IntentEdit
from prism.intent.task import PERSONALIZED, as_intent, resolve_task, task_from_intent

__all__ = ["Intent", "IntentEdit", "compile_instruction", "edit_intent", "check_intent", "intent_conflicts",
           "intent_notes", "IntentConflictError", "task_from_intent", "resolve_task", "as_intent", "PERSONALIZED",
           "CONSTRAINT_KINDS", "GOAL_KINDS"]
