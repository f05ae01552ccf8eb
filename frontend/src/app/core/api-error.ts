import { HttpErrorResponse } from '@angular/common/http';

/** A failed request, with a message meant for the person using the app. */
export class ApiError extends Error {
  constructor(
    message: string,
    readonly status: number,
    readonly code: string,
  ) {
    super(message);
    this.name = 'ApiError';
  }
}

interface ErrorBody {
  error?: { code?: unknown; message?: unknown };
}

/** The `{"error": {"code", "message"}}` body of an API error, whatever form it was read in. */
async function errorBody(error: unknown): Promise<ErrorBody | null> {
  try {
    if (error instanceof Blob) return JSON.parse(await error.text()) as ErrorBody;
    if (typeof error === 'string') return JSON.parse(error) as ErrorBody;
    if (typeof error === 'object' && error !== null) return error as ErrorBody;
  } catch {
    // Not JSON (a proxy's HTML page, say): fall back to the status line.
  }
  return null;
}

function sentence(text: string): string {
  const trimmed = text.trim();
  const capital = trimmed.charAt(0).toUpperCase() + trimmed.slice(1);
  return /[.!?]$/.test(capital) ? capital : `${capital}.`;
}

/** Turns a failed HTTP call into an `ApiError` whose message says in plain words what happened. */
export async function toApiError(error: HttpErrorResponse): Promise<ApiError> {
  if (error.status === 0) {
    return new ApiError(
      'The server could not be reached. Check that Sketch2Cloth is running, then try again.',
      0,
      'unreachable',
    );
  }
  const body = (await errorBody(error.error))?.error;
  const code = typeof body?.code === 'string' ? body.code : 'http_error';
  if (typeof body?.message === 'string' && body.message.trim()) {
    const busy = error.status === 503 ? ' Please try again in a moment.' : '';
    return new ApiError(sentence(body.message) + busy, error.status, code);
  }
  const status = `${error.status} ${error.statusText}`.trim();
  return new ApiError(`The server could not do this (it answered ${status}).`, error.status, code);
}

/** The message to show for anything an action threw. */
export function describeError(error: unknown): string {
  if (error instanceof ApiError) return error.message;
  const detail = error instanceof Error ? error.message : String(error);
  return sentence(`Something went wrong in the app: ${detail}`);
}
