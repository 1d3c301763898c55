using System.Collections;

namespace ClumsyCore.Tests.Reliability;

/// <summary>
/// A condition that never fires and is its own enumerator; its <c>Current</c> throws <c>ex</c> from
/// poll <c>throwAfter</c> on (0-based: 0 throws on the first poll); <see cref="Disposed"/> counts its disposals.
/// </summary>
internal sealed class CurrentThrows(Exception ex, int throwAfter) : IEnumerable<bool>, IEnumerator<bool>
{
    private int _polls;

    public int Disposed { get; private set; }

    public bool Current => _polls > throwAfter ? throw ex : false;

    object IEnumerator.Current => Current;

    public IEnumerator<bool> GetEnumerator() => this;

    IEnumerator IEnumerable.GetEnumerator() => this;

    public bool MoveNext()
    {
        _polls++;
        return true;
    }

    public void Reset() => throw new NotSupportedException();

    public void Dispose() => Disposed++;
}
