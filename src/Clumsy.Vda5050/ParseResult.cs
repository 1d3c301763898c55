namespace Clumsy.Vda5050;

/// <summary>The result of reading an incoming message: the message, or the error to report.</summary>
/// <typeparam name="T">The message type.</typeparam>
/// <remarks><b>Threads.</b> Immutable once made; any thread.</remarks>
public sealed class ParseResult<T>
    where T : Vda5050Message
{
    private ParseResult(T? message, Vda5050Error? error)
    {
        Message = message;
        Error = error;
    }

    /// <summary>The message, when it was read.</summary>
    public T? Message { get; }

    /// <summary>The validationError, when it was not.</summary>
    public Vda5050Error? Error { get; }

    /// <summary>A message that was read.</summary>
    internal static ParseResult<T> Ok(T message) => new(message, null);

    /// <summary>A message that was refused.</summary>
    internal static ParseResult<T> Fail(Vda5050Error error) => new(null, error);
}
