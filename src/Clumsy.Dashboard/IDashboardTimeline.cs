namespace Clumsy.Dashboard;

/// <summary>
/// A timeline the page can scrub: a replay's position, played or held. Given to
/// <see cref="DashboardServer.SetTimeline"/>, it adds a play/pause button and a slider to the page
/// (<c>POST /api/timeline/{play|pause|seek}</c>, <c>seek?t=SECONDS</c>).
/// </summary>
/// <remarks>Every member may be called from any thread.</remarks>
public interface IDashboardTimeline
{
    /// <summary>How long the timeline is.</summary>
    TimeSpan Duration { get; }

    /// <summary>Where it is now.</summary>
    TimeSpan Position { get; }

    /// <summary>Whether it moves on by itself (at the wall clock's speed).</summary>
    bool Playing { get; }

    /// <summary>Goes to <paramref name="position"/> (clamped to the timeline).</summary>
    /// <param name="position">Where to.</param>
    void Seek(TimeSpan position);

    /// <summary>Moves on from where it is (from the start once it reached the end).</summary>
    void Play();

    /// <summary>Holds where it is.</summary>
    void Pause();
}
