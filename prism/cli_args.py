"""How the CLI's options are declared: value parsers, the naming rules every subcommand shares
(``PrismParser``: old spellings, ``--resume DIR``), the flags that are fields of the run settings
(``_setting``, one per field: ``_every_setting``) and the defaults every --help shows. The
subcommands themselves are in :mod:`prism.cli`."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def parse_steps(text: str) -> int:
    """'5M' -> 5_000_000, '200k' -> 200_000, '12345' -> 12345."""
    t = str(text).strip().lower().replace("_", "")
    mult = {"k": 1_000, "m": 1_000_000, "g": 1_000_000_000}
    try:
        if t and t[-1] in mult:
            return int(float(t[:-1]) * mult[t[-1]])
        return int(float(t))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a step count: {text!r} (examples: 5M, 200k, 100000)") from None


def parse_layer_sizes(text: str) -> tuple[int, ...]:
    """'64,64' -> (64, 64); every size a positive integer."""
    try:
        sizes = tuple(int(p) for p in str(text).split(","))
    except ValueError:
        sizes = ()
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"not layer sizes: {text!r} (positive integers, e.g. 64 or 64,64)")
    return sizes


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"not a positive integer: {text!r}")
    return value


def _print_out(text: str) -> None:
    """Print ``text`` to stdout; if the reader of a pipe has gone (``prism ... | head -1``), exit
    quietly with status 141 (128 + SIGPIPE) as a command killed by SIGPIPE would."""
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        import os
        try:  # the interpreter's final flush of what is left in the buffer must not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        raise SystemExit(141) from None


def _print_json(obj) -> None:
    _print_out(json.dumps(obj, indent=2, default=str))


# ------------------------------------------------------------------ names and resume
RESUME_HELP = ("continue the work already in --out from its checkpoints; --resume DIR is short for "
               "--out DIR --resume (default: off)")


class _ResumeAction(argparse.Action):
    """``--resume`` alone: a switch (True); ``--resume DIR``: the run directory (turned into
    ``--out DIR --resume`` once parsing is done)."""

    def __init__(self, option_strings, dest, **kwargs):
        kwargs.update(nargs="?", const=True, default=False, metavar="DIR")
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)


class PrismParser(argparse.ArgumentParser):
    """An ArgumentParser that applies the CLI's naming rules once a command line is parsed: an older
    spelling of an input (a positional file, ``--source``) fills the same destination as the new
    one, ``--resume DIR`` becomes ``--out DIR --resume``, and inputs that only an old spelling or
    ``--resume DIR`` could give are checked for being present."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.inputs: dict[str, tuple[str, list, object]] = {}   # dest -> (option, [(alias dest, spelling)], default)
        self.needed: dict[str, str] = {}                         # dest -> option, required after the rules
        self.resumable = False
        self.setting_flags: dict[str, str] = {}                  # dest -> settings key (see _every_setting)

    def _with_needed_marked(self, fmt):
        """``fmt()`` with the actions that the rules require marked required, for the usage line."""
        marked = [a for a in self._actions if a.dest in self.needed and a.option_strings and not a.required]
        for a in marked:
            a.required = True
        try:
            return fmt()
        finally:
            for a in marked:
                a.required = False

    def format_usage(self) -> str:
        return self._with_needed_marked(super().format_usage)

    def format_help(self) -> str:
        return self._with_needed_marked(super().format_help)

    def parse_known_args(self, args=None, namespace=None):
        namespace, rest = super().parse_known_args(args, namespace)
        self._apply_rules(namespace)
        return namespace, rest

    def _apply_rules(self, ns: argparse.Namespace) -> None:
        for dest, (option, aliases, default) in self.inputs.items():
            given = [(option, getattr(ns, dest, None))]
            given += [(spelt, vars(ns).pop(alias, None)) for alias, spelt in aliases]
            given = [(spelt, v) for spelt, v in given if v is not None and v != []]
            for spelt, v in given[1:]:
                if v != given[0][1]:
                    self.error(f"{given[0][0]} and {spelt} both give {option}, with different values; give it once")
            setattr(ns, dest, given[0][1] if given else default)
        if self.resumable and isinstance(ns.resume, str):
            if ns.out is not None and Path(ns.out) != Path(ns.resume):
                self.error(f"--resume {ns.resume} is short for --out {ns.resume} --resume, but --out "
                           f"names {ns.out}; give the run directory once")
            ns.out, ns.resume = ns.resume, True
        if self.resumable and ns.resume and ns.out is None:
            self.error("--resume continues the work in --out: give --out DIR (or --resume DIR)")
        # --<settings key> VALUE is one more --set KEY=VALUE, after those of --set
        given = [f"{key}={value}" for dest, key in self.setting_flags.items()
                 if (value := vars(ns).pop(dest, None)) is not None]
        if given:
            ns.sets = (getattr(ns, "sets", None) or []) + given
        missing = [option for dest, option in self.needed.items() if getattr(ns, dest, None) in (None, [])]
        if missing:
            self.error(f"the following arguments are required: {', '.join(missing)}")


def _input(sp: PrismParser, option: str, help: str, *, old: tuple[str, ...] = (), positional: bool = False,
           required: bool = False, default=None, nargs=None, metavar=None) -> None:
    """Add the input ``option`` (e.g. --dataset) to ``sp``, with its older spellings as hidden
    aliases: ``old`` option strings and, with ``positional``, a positional argument."""
    dest = option.lstrip("-").replace("-", "_")
    note = "(required)" if required else f"(default: {default})" if default is not None else "(default: not set)"
    sp.add_argument(option, dest=dest, nargs=nargs, metavar=metavar, default=None, help=f"{help} {note}")
    aliases = []
    for k, spelt in enumerate(old):
        alias = f"_old_{dest}_{k}"
        sp.add_argument(spelt, dest=alias, nargs=nargs, metavar=metavar, default=None, help=argparse.SUPPRESS)
        aliases.append((alias, spelt))
    if positional:
        alias = f"_old_{dest}_pos"
        sp.add_argument(alias, nargs="*" if nargs in ("+", "*") else "?", default=None, help=argparse.SUPPRESS)
        aliases.append((alias, f"the positional {metavar or dest.upper()}"))
    sp.inputs[dest] = (option, aliases, default)
    if required:
        sp.needed[dest] = option


def _out(sp: PrismParser, help: str, *, resumable: bool = False, required: bool = True, default=None) -> None:
    """Add --out (what the command writes) and, with ``resumable``, --resume (see RESUME_HELP)."""
    if resumable:
        sp.add_argument("--out", default=default, help=f"{help}; --resume DIR also gives it (required)"
                        if required else help)
        sp.add_argument("--resume", action=_ResumeAction, help=RESUME_HELP)
        sp.resumable = True
        if required:
            sp.needed["out"] = "--out"
    else:
        sp.add_argument("--out", required=required, default=default, help=help)


def _config_options(sp: PrismParser) -> None:
    """--config and --set: settings over the preset (prism.config; `prism config` prints them all)."""
    sp.add_argument("--config", metavar="FILE",
                    help="settings over the preset: a YAML/JSON file nested as `prism config` prints it "
                         "(default: none)")
    sp.add_argument("--set", action="append", metavar="KEY=VALUE", dest="sets",
                    help="one setting over the preset and --config, e.g. refine.ppo.total_steps=200000; "
                         "repeatable (default: none)")
    sp.add_argument("--threads", type=_positive_int, metavar="N",
                    help="CPU threads each stage uses in all (data-parallel ranks and candidates trained at "
                         "once share them), over --config and --set; fewer leaves cores to another job "
                         "(default: the settings', 2)")


def _resolved(a, preset: str = "default"):
    """The settings a command runs with: preset < --config < --set < --threads."""
    from prism.config import resolve_config
    return resolve_config(preset, a.config, a.sets, threads=a.threads)


def _config_value(key: str):
    from prism.config import PRESETS
    node = PRESETS["default"]
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _setting(sp: PrismParser, flag: str, type, key: str, help: str = "", choices=None) -> None:
    """A flag for one field of the run settings (``key`` in prism.config): its default is the
    default preset's, shown here and defined there only; given, it wins over --config and --set."""
    sp.add_argument(flag, type=type, default=None, choices=choices, dest=key.replace(".", "__"),
                    metavar=None if choices else flag.lstrip("-").replace("-", "_").upper(),
                    help=f"{help + ' ' if help else ''}(default: {_config_value(key)}; setting {key})")


def _setting_leaves(node, prefix: str = ""):
    """(dotted key, value) of every field of the run settings, depth first (mappings are one field)."""
    from dataclasses import fields, is_dataclass
    for f in fields(node):
        value = getattr(node, f.name)
        if is_dataclass(value):
            yield from _setting_leaves(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", value


def _every_setting(sp: PrismParser, *sections: str, skip: tuple[str, ...] = ()) -> None:
    """One flag per field of the run settings under ``sections`` (all when none), spelt as its key in
    `prism config` (``--refine.ppo.num_envs 64``; the value is read as YAML, like --set's), so every
    field can be set from the command line and its default is shown in --help. Fields that already
    have a flag in ``sp`` (``--envs``, or one named in ``skip``) keep only that one; per-stage seeds
    follow --seed."""
    from prism.config import PRESETS, STAGE_SEEDS
    taken = {act.dest for act in sp._actions}
    seeds = {".".join(p) for p in STAGE_SEEDS}
    group = sp.add_argument_group(
        "every setting", "one flag per field of `prism config` (defaults: the default preset's); "
                         "over --config and --set, under the flags above")
    for key, default in _setting_leaves(PRESETS["default"]):
        if (sections and not key.startswith(tuple(s + "." for s in sections))) \
                or key.replace(".", "__") in taken or key in seeds or key in skip:
            continue
        dest = "setting:" + key
        group.add_argument("--" + key, dest=dest, metavar="VALUE", default=None,
                           help=f"(default: {json.dumps(default, default=list)})")
        sp.setting_flags[dest] = key


def _settings(a, prefix: str) -> dict:
    """The ``_setting`` flags given on the command line under ``prefix`` (e.g. "refine.ppo"), by field."""
    head = prefix.replace(".", "__") + "__"
    return {k[len(head):]: v for k, v in vars(a).items()
            if k.startswith(head) and "__" not in k[len(head):] and v is not None}


def _command(sub, name: str, help: str, example: str) -> PrismParser:
    """A subcommand whose --help ends with one example invocation."""
    return sub.add_parser(name, help=help, description=help, epilog=f"example:\n  {example}",
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def _default_note(action: argparse.Action) -> str:
    if action.required:
        return "(required)"
    if action.default is None:
        return "(default: not set)"
    if isinstance(action, argparse._StoreTrueAction):
        return "(default: off)"
    if isinstance(action, argparse._StoreFalseAction):
        return "(default: on)"
    return f"(default: {action.default})".replace("%", "%%")


METAVARS = {"policy": "FILE", "dataset": "FILE", "extra": "FILE", "instruction": "TEXT", "runs": "DIR"}


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every option of every subcommand ends its help with its default (or says required / unset);
    the inputs of the naming scheme show the same metavar everywhere (--dataset FILE)."""
    for action in parser._actions:
        if action.option_strings and action.metavar is None and action.dest in METAVARS:
            action.metavar = METAVARS[action.dest]
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _show_defaults(sub)
        elif action.option_strings and action.help is not argparse.SUPPRESS and \
                not isinstance(action, (argparse._HelpAction, argparse._VersionAction)) and \
                "(default" not in (action.help or "") and "(required)" not in (action.help or ""):
            action.help = f"{action.help or ''} {_default_note(action)}".strip()
