using System.Collections;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// A movement that is its own one enumerator: yields <c>ticks</c> times a run; <see cref="Dispose"/> counts
/// and rewinds it, so it can be run again. Counts are read from any thread.
/// </summary>
internal sealed class CountingEnumerator(int ticks) : IEnumerable<bool>, IEnumerator<bool>
{
    private int _position;
    private int _moveNexts;
    private int _disposed;

    public int MoveNexts => Volatile.Read(ref _moveNexts);

    public int Disposed => Volatile.Read(ref _disposed);

    public bool Current => true;

    object IEnumerator.Current => Current;

    public IEnumerator<bool> GetEnumerator() => this;

    IEnumerator IEnumerable.GetEnumerator() => this;

    public bool MoveNext()
    {
        Interlocked.Increment(ref _moveNexts);
        return _position++ < ticks;
    }

    public void Reset() => _position = 0;

    public void Dispose()
    {
        Interlocked.Increment(ref _disposed);
        _position = 0;
    }
}
