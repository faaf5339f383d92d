"""ONVIF credentials from a file or an environment variable, kept out of every log.

A credentials file holds either one line ``username:password`` or two YAML keys
``username:`` and ``password:``; it should be readable by its owner only (a looser mode is
reported, not refused). The environment variable holds ``username:password``. The password is
never part of ``repr``/``str`` or of any error message."""
from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Credentials:
    username: str
    password: str = field(repr=False)
    source: str = ''          # where they came from, for logs ("file /etc/...", "env PTZ_...")

    def __str__(self) -> str:
        return f'{self.username or "(no user)"} from {self.source or "nowhere"}'


class CredentialsError(ValueError):
    pass


def _parse(text: str, where: str) -> tuple[str, str]:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith('#')]
    keys = {}
    for ln in lines:
        key, sep, value = ln.partition(':')
        if sep and key.strip() in ('username', 'password'):
            keys[key.strip()] = value.strip().strip('"').strip("'")
    if keys:
        if 'username' not in keys or 'password' not in keys:
            raise CredentialsError(f'{where}: needs both "username:" and "password:" entries')
        return keys['username'], keys['password']
    if len(lines) != 1 or ':' not in lines[0]:
        raise CredentialsError(f'{where}: expected one line "username:password" '
                               'or "username:" and "password:" entries')
    user, _, password = lines[0].partition(':')
    return user.strip(), password


def load_credentials(path: str = '', env_var: str = '', environ=None) -> tuple[Credentials, list[str]]:
    """Credentials from ``path`` if given, else from ``env_var`` if set, else anonymous.
    Returns them with a list of warnings (loose file permissions)."""
    environ = os.environ if environ is None else environ
    warnings: list[str] = []
    if path:
        try:
            st = os.stat(path)
            with open(path) as f:
                text = f.read()
        except OSError as err:
            raise CredentialsError(f'credentials file {path}: {err.strerror}') from None
        if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
            warnings.append(f'credentials file {path} is readable by others '
                            f'(mode {stat.S_IMODE(st.st_mode):o}); chmod 600 it')
        user, password = _parse(text, f'credentials file {path}')
        return Credentials(user, password, f'file {path}'), warnings
    if env_var:
        value = environ.get(env_var)
        if value:
            if ':' not in value:
                raise CredentialsError(f'environment variable {env_var}: expected "username:password"')
            user, _, password = value.partition(':')
            return Credentials(user, password, f'environment variable {env_var}'), warnings
    return Credentials('', '', 'none (anonymous)'), warnings
