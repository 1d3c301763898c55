namespace Clumsy.Sim.Missions;

/// <summary>An obstacle of a mission and when it is in the world.</summary>
public sealed class MissionObstacle
{
    /// <summary>Creates the entry.</summary>
    /// <param name="obstacle">The obstacle.</param>
    /// <param name="appearAt">When it appears, from the mission's start.</param>
    /// <param name="disappearAt">When it is taken away, from the mission's start; null: it stays.</param>
    /// <exception cref="ArgumentNullException"><paramref name="obstacle"/> is null.</exception>
    public MissionObstacle(Obstacle obstacle, TimeSpan appearAt, TimeSpan? disappearAt)
    {
        ArgumentNullException.ThrowIfNull(obstacle);
        Obstacle = obstacle;
        AppearAt = appearAt;
        DisappearAt = disappearAt;
    }

    /// <summary>The obstacle.</summary>
    public Obstacle Obstacle { get; }

    /// <summary>When it appears, from the mission's start.</summary>
    public TimeSpan AppearAt { get; }

    /// <summary>When it is taken away, from the mission's start; null: it stays.</summary>
    public TimeSpan? DisappearAt { get; }
}
